"""Benchmark: the experiment runner's throughput and parallel speed-up, same run.

Usage::

    python scripts/bench_experiment.py [--trials 16] [--trial-fn reference|execution]
        [--work 4000000] [--time-limit 5] [--no-dask]

Runs the same trials three times, each into a fresh results file, and times each run from
the call of ``run_trials`` to its return (pool or cluster start-up included):

- a local pool of 1 worker process;
- a local pool of 2 worker processes;
- a Dask ``LocalCluster`` of 2 worker processes (1 thread each) that this script starts on
  loopback (127.0.0.1), the runner connecting to it by its ``tcp://`` address.

The trial is the closed-loop execution (``hds_pbd.execution.run_trial``, path ``effort``,
short time limit) with ``--trial-fn execution``, else the CPU-bound reference trial
(``hds_pbd.experiment.reference``); the output says which. Throughput is trials per
core-minute (trials / (wall minutes x workers)); the speed-up is wall(1 worker) / wall(run);
"in trials" is the trials' own wall time summed over the run's wall time (at most the
number of workers: what is missing is the runner's overhead). The machine's 1-minute load
average is printed beside each run: on a shared machine other work takes cores, and the
speed-up with them.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

from hds_pbd.experiment.runner import run_trials


def _specs(kind: str, n: int, work: int, time_limit: float) -> list[dict]:
    if kind == "execution":
        return [
            {
                "path_name": "effort",
                "trial": k,
                "seed": k,
                "disposition": "effort",
                "perturb": "default",
                "config": {"time_limit_s": time_limit},
            }
            for k in range(n)
        ]
    return [{"path_name": "reference", "trial": k, "seed": k, "work": work} for k in range(n)]


def _trial_fn(kind: str):
    if kind == "execution":
        from hds_pbd.execution import run_trial

        return run_trial
    from hds_pbd.experiment.reference import reference_trial

    return reference_trial


def _timed(fn, specs, workdir: Path, label: str, **kwargs) -> dict:
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    rows = run_trials(fn, specs, workdir / f"{label}.csv", progress=False, **kwargs)
    wall = time.perf_counter() - t0
    infra = int(rows["infra_failure"].sum())
    busy = float(rows["wall_time"].sum()) / wall  # worker-seconds inside trials per second
    return {
        "run": label,
        "wall": wall,
        "load": load,
        "infra": infra,
        "rows": len(rows),
        "busy": busy,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=16)
    parser.add_argument("--trial-fn", choices=("reference", "execution"), default="reference")
    parser.add_argument(
        "--work", type=int, default=4_000_000, help="reference trial steps (~0.4 s)"
    )
    parser.add_argument("--time-limit", type=float, default=5.0, help="execution trials, s")
    parser.add_argument("--no-dask", action="store_true", help="skip the Dask cluster run")
    args = parser.parse_args(argv)

    kind = args.trial_fn
    fn = _trial_fn(kind)
    specs = _specs(kind, args.trials, args.work, args.time_limit)
    what = (
        f"hds_pbd.execution.run_trial (effort path, time limit {args.time_limit:g} s)"
        if kind == "execution"
        else f"the CPU-bound reference trial ({args.work} pendulum steps)"
    )
    print(f"trial: {what}; {args.trials} trials per run; {os.cpu_count()} cores")
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        runs.append((1, _timed(fn, specs, work, "pool-1", workers=1)))
        runs.append((2, _timed(fn, specs, work, "pool-2", workers=2)))
        if not args.no_dask:
            try:
                from distributed import LocalCluster
            except ImportError:
                print("(no Dask run: the distributed package is not installed)")
            else:
                with LocalCluster(
                    n_workers=2,
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",
                    dashboard_address=None,
                ) as cluster:
                    runs.append(
                        (
                            2,
                            _timed(
                                fn,
                                specs,
                                work,
                                "dask-2",
                                dask_address=cluster.scheduler_address,
                            ),
                        )
                    )
    base = runs[0][1]["wall"]
    print()
    print(
        f"{'run':<8} {'workers':>7} {'wall (s)':>9} {'trials/core-min':>16} "
        f"{'speed-up':>9} {'in trials':>9} {'load avg':>9} {'infra':>6}"
    )
    for workers, r in runs:
        per_core_min = r["rows"] / (r["wall"] / 60.0 * workers)
        print(
            f"{r['run']:<8} {workers:>7} {r['wall']:>9.2f} {per_core_min:>16.1f} "
            f"{base / r['wall']:>8.2f}x {r['busy']:>9.2f} {r['load']:>9.2f} {r['infra']:>6}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
