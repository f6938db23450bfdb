"""Closed-loop trials with a chosen Process Monitor, the demonstrations read by another.

Runs the first N trials of the default experiment's perturbations (base seed ``--seed``,
trial k with :func:`hds_pbd.experiment.cli.trial_seed`) of one disposition's path on the
Scorbot, with ``--monitor`` in the loop and ``--demo-monitor`` (default: the same) reading
the bundled demonstrations into the commands and the path; on local worker processes.
Prints each trial and the count seated, with the mean execution time of those.

Usage::

    python scripts/loop_monitors.py --monitor faces --demo-monitor geometric [--trials 20]
        [--disposition reliability] [--seed 0] [--workers 2]
"""

from __future__ import annotations

import argparse
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from functools import partial

os.environ.setdefault("DRAKE_ALLOW_NETWORK", "none")

from hds_pbd.execution import run_trial  # noqa: E402
from hds_pbd.experiment.cli import trial_seed  # noqa: E402


def one_trial(k: int, *, disposition: str, seed: int, monitor: str, demo_monitor: str) -> dict:
    """Trial k of the default experiment's perturbations (a row of :func:`run_trial`)."""
    return run_trial(
        {
            "path_name": disposition,
            "trial": k,
            "seed": trial_seed(seed, k),
            "perturb": "default",
            "config": {"monitor": monitor},
            "demo_monitor": demo_monitor,
        }
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--monitor", default="geometric", help="the monitor in the loop")
    parser.add_argument("--demo-monitor", help="the one reading the demonstrations")
    parser.add_argument("--disposition", default="reliability")
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0, help="base perturbation seed")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args(argv)
    run = partial(
        one_trial,
        disposition=args.disposition,
        seed=args.seed,
        monitor=args.monitor,
        demo_monitor=args.demo_monitor or args.monitor,
    )
    if args.workers > 0:
        with ProcessPoolExecutor(args.workers) as pool:
            rows = list(pool.map(run, range(args.trials)))
    else:
        rows = [run(k) for k in range(args.trials)]
    for row in rows:
        print(
            f"trial {row['trial']:3d}  {row['reason']:<40.40} {row['execution_time']:6.2f} s"
            f"  {row['path']}"
        )
    seated = [r for r in rows if r["success"]]
    mean = sum(r["execution_time"] for r in seated) / len(seated) if seated else float("nan")
    print(
        f"{args.monitor} in the loop, demonstrations read by {args.demo_monitor or args.monitor}"
        f": {len(seated)} of {len(rows)} seated, {mean:.1f} s mean execution time of those"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
