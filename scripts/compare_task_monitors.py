"""Compare a built task's learned monitor with its geometric one on held-out demonstrations.

Usage::

    .venv/bin/python scripts/compare_task_monitors.py DIR [--seeds N] [--seed0 S]
        [--jobs J] [--sketch W.yaml ...] [--recordings OUT] [--json FILE]

Simulates every sketch the task ships
(:func:`hds_pbd.demonstration.task_monitor.task_sketches`; or the ``--sketch`` files) with
seeds ``S .. S + N - 1`` (pick seeds that ``hds-pbd task train-monitor`` did not use:
its ``DIR/monitor/training.json`` lists them), writes the recordings to ``OUT`` (when
given), and prints per sketch and over all the figures of the learned monitor of ``DIR``
(``DIR/monitor/weights.npz``) and of the geometric monitor: per-sample accuracy against the
truth with hysteresis (mean over recordings, and the worst), median event-detection
delay, missed and spurious events, state paths equal to the truth
(:class:`hds_pbd.contact.learned.pipeline.Figures`), and compute per sample.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from hds_pbd.contact.learned.pipeline import score_monitor
from hds_pbd.contact.task_contact import load_task_contact, make_task_monitor
from hds_pbd.demonstration.task_monitor import simulate_sketches, task_sketches
from hds_pbd.demonstration.waypoints import load_waypoints
from hds_pbd.recording import save_recording


def main(argv: list[str] | None = None) -> int:
    """Simulate, score, print; returns the exit status."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("directory", metavar="DIR")
    ap.add_argument("--seeds", type=int, default=10, help="demonstrations per sketch")
    ap.add_argument("--seed0", type=int, default=9000, help="the first seed")
    ap.add_argument("--jobs", type=int, default=2, help="processes simulating")
    ap.add_argument("--sketch", action="append", default=[], help="only these sketches")
    ap.add_argument("--recordings", metavar="OUT", help="write the recordings here")
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = ap.parse_args(argv)

    contact = load_task_contact(args.directory)
    sketches = [Path(p) for p in args.sketch] or task_sketches(args.directory)
    seeds = list(range(args.seed0, args.seed0 + args.seeds))
    recs = simulate_sketches(
        args.directory,
        sketches,
        seeds,
        jobs=args.jobs,
        progress=lambda line: print(line, file=sys.stderr, flush=True),
    )
    if args.recordings:
        out = Path(args.recordings)
        out.mkdir(parents=True, exist_ok=True)
        for path, per in zip(sketches, recs):
            for seed, rec in zip(seeds, per):
                save_recording(rec, out / f"{path.stem}_{seed}.csv")
    groups = {load_waypoints(p).strategy: per for p, per in zip(sketches, recs)}
    groups["all"] = [r for per in recs for r in per]
    results: dict[str, dict[str, object]] = {}
    for name, group in groups.items():
        results[name] = {}
        for kind in ("learned", "geometric"):
            fig, us = score_monitor(lambda n, k=kind: make_task_monitor(k, n, contact), group)
            results[name][kind] = {**fig.to_dict(), "us_per_sample": round(us, 1)}
            print(f"{name:18s} {kind:9s} {fig.line()}  {us:.0f} us/sample")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
