"""Benchmark: the Process Monitors on simulated motions they were not tuned on.

Simulates held-out motions of the free spindle (hydroelastic contact, 1 ms steps): the
scripted insertion (hds_pbd.plant.motions) with other tilts, squeezes and speeds, and a
spindle held seated for 2 s (the monitor started in the seated formation, as one running
since before the hold, and in the task's start); records the sensors at 1 kHz with the
given noise (default 0.5 mm, 0.5°, 0.2 mm on δ, 0.2 N) and the ground truth; two hovers
(the spindle brought towards its first contact as in the insertion, then held 2 s 0.7 mm
and 0.15 mm short of it: any event is spurious); adds any
recordings given on the command line (e.g. the shipped demonstrations); then runs each
monitor offline and prints per-sample accuracy, event-detection delay (also by kind of
event, with the missed events that were recognised up to 50 ms early), missed and spurious
events, and compute time per sample, as a ratio to the plant's own simulation time per
sample measured in the same run. With ``--compare`` it also runs the monitors of another
copy of ``hds_pbd/contact/monitors.py`` (say, an earlier version saved elsewhere) on the same
motions, in alternating rounds, and prints their time per sample as a ratio and whether
they recognise the same formation at every sample.

Usage::

    python scripts/bench_monitor.py [--monitors geometric,learned] [--motions 4] [REC.csv ...]
    python scripts/bench_monitor.py --monitors geometric --compare /tmp/old/monitors.py
    python scripts/bench_monitor.py --monitors geometric,learned --bound
    python scripts/bench_monitor.py --monitors learned --weights build/other.npz
    python scripts/bench_monitor.py --monitors geometric,learned --every 5

``--every 5`` feeds the monitors every fifth sample only, as the closed loop does: its
Process Monitor updates every 5 ms (``hds_pbd.systems.periods.HDS_PERIOD_S``) and reads the
1 kHz sensors' latest sample, so the loop's monitor sees 200 Hz at the loop's noise.

``--bound`` also records the noise-free sensor readings and prints, per kind of true event,
how soon an ideal detector could read it: one that knows the change each event makes to
the noise-free readings, from the event's sample on, and tests it against white noise of
the benchmark's level (:func:`hds_pbd.metrics.ideal_detection_delay`), against the
signals going on as they were. It bounds a monitor that expects nothing, and only where
the change begins at the truth's event, as at a contact onset (the truth counts the contact
from the first 0.05 N). It also prints, per motion, the per-sample accuracy of that ideal
detector at the samples fed (``--every``): right everywhere but while it waits for each
true event (:func:`hds_pbd.metrics.ideal_accuracy`), an upper bound for a monitor that
expects nothing. A monitor that expects the event can be quicker: the learned
monitor, trained on such motions, takes the approach seen in the pose as evidence of the
contact to come. And where the truth changes after the signals did (it keeps a primitive
while its points are within 0.1 mm, after the force has gone), any monitor can be.
"""

from __future__ import annotations

import argparse
import dataclasses as dc
import importlib.util
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from hds_pbd.contact.evaluation import (
    BENCHMARK_NOISE,
    BOUND_Z,
    every_nth,
    ideal_bounds,
    per_event,
    spindle_labeller,
)
from hds_pbd.contact.monitor_api import run_monitor
from hds_pbd.contact.monitors import make_monitor
from hds_pbd.demonstration.scripted import HOVER_GAPS, hover_path, simulate_motion
from hds_pbd.metrics import accuracy, events, ideal_accuracy, match_events
from hds_pbd.recording import Recording, load_recording

CATALOGUE_LABELLER = spindle_labeller()
CATALOGUE = CATALOGUE_LABELLER.catalogue
NOISE = BENCHMARK_NOISE
simulate = simulate_motion  # the name scripts/simulate_*.py import


#: Constructor options by monitor kind (``--weights`` sets the learned monitor's ``path``).
MONITOR_OPTIONS: dict[str, dict[str, Any]] = {}


def score(rec: Recording, kind: str, start: str | None = None) -> dict:
    monitor = make_monitor(kind, NOISE, **MONITOR_OPTIONS.get(kind, {}))
    t0 = time.perf_counter()
    labels = run_monitor(monitor, rec.times, rec.poses, rec.forces, start=start, onset=False)
    per_sample = (time.perf_counter() - t0) / len(rec)
    return _scores(rec, labels, per_sample)


def _scores(rec: Recording, labels: list[str], per_sample: float) -> dict:
    match = match_events(events(rec.times, rec.truth), events(rec.times, labels))
    return {
        "per_event": per_event(match),
        "accuracy": accuracy(rec.truth, labels),
        "delay_median_s": match.median_delay_s,
        "true_events": len(match.matches) if hasattr(match, "matches") else None,
        "missed": len(match.missed),
        "spurious": len(match.spurious),
        "per_sample_s": per_sample,
        "samples": len(rec),
    }


def print_per_event(rows: list[tuple[str, dict]]) -> None:
    """Detection delays by kind of true event over all motions (ms)."""
    kinds: dict[str, list[tuple[float | None, bool]]] = {}
    for _, r in rows:
        for kind, delay, early in r["per_event"]:
            kinds.setdefault(kind, []).append((delay, early))
    print(f"  {'true event':<30} {'n':>3} {'delays ms (median; min-max)':>28} {'missed':>6} early")
    for kind, found in kinds.items():
        delays = sorted(d * 1e3 for d, _ in found if d is not None)
        text = f"{np.median(delays):.0f}; {delays[0]:.0f}-{delays[-1]:.0f}" if delays else "-"
        missed = sum(d is None for d, _ in found)
        early = sum(e for _, e in found)
        print(f"  {kind:<30} {len(found):>3} {text:>28} {missed:>6} {early:>5}")


def print_bounds(rows: list[tuple], monitor_rows: dict[str, list[tuple[str, dict]]]) -> None:
    """The ideal detector's delays by kind of true event, beside each monitor's (ms)."""

    def ms(values: list) -> str:
        found = sorted(v * 1e3 for v in values if v is not None)
        return f"{np.median(found):.0f}" if found else "-"

    kinds: dict[str, list[tuple]] = {}
    for kind, force_only, with_pose, needed in rows:
        kinds.setdefault(kind, []).append((force_only, with_pose, needed))
    z_head = "/".join(f"{z:g}" for z in BOUND_Z)
    names = list(monitor_rows)
    print(
        "\nideal detector (knows each change exactly), median delay in ms at z = "
        f"{z_head} σ: from the load cells alone (force noise {NOISE['force_std']} N), and "
        "from the load cells and the pose sensor; the force noise that would let the load "
        "cells alone read the event in 10 ms at z = 4; each monitor's median delay"
    )
    print(
        f"  {'true event':<30} {'n':>3} {'load cells':>16} {'+ pose':>16} "
        f"{'noise for 10 ms':>15} " + " ".join(f"{n:>10}" for n in names)
    )
    monitor_delays: dict[str, dict[str, list]] = {n: {} for n in names}
    for n, mrows in monitor_rows.items():
        for _, r in mrows:
            for kind, delay, _ in r["per_event"]:
                monitor_delays[n].setdefault(kind, []).append(delay)

    def zs(found: list[list]) -> str:
        return "/".join(f"{ms([d[i] for d in found]):>4}" for i in range(len(BOUND_Z)))

    for kind, found in kinds.items():
        need = np.median([nd for _, _, nd in found])
        print(
            f"  {kind:<30} {len(found):>3} {zs([f for f, _, _ in found]):>16} "
            f"{zs([p for _, p, _ in found]):>16} {need:>13.3f} N "
            + " ".join(f"{ms(monitor_delays[n].get(kind, [])):>10}" for n in names)
        )
    every = {n: [d for v in monitor_delays[n].values() for d in v] for n in names}
    print(
        f"  {'all events':<30} {len(rows):>3} {zs([r[1] for r in rows]):>16} "
        f"{zs([r[2] for r in rows]):>16} {'':>15} " + " ".join(f"{ms(every[n]):>10}" for n in names)
    )


def load_monitors_module(path: str) -> Callable[..., Any]:
    """``make_monitor`` of another copy of the monitors module (its folder on the path)."""
    file = Path(path).resolve()
    sys.path.insert(0, str(file.parent))
    spec = importlib.util.spec_from_file_location(f"compared_{file.stem}", file)
    if spec is None or spec.loader is None:
        raise SystemExit(f"--compare: cannot load {file}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module.make_monitor


def compare(recs: list[Recording], kind: str, other: Callable[..., Any], rounds: int) -> dict:
    """Time per sample of this and the other ``make_monitor``'s monitor, best of alternating
    rounds per recording; and the recordings where their formations differ somewhere. Both
    take the same constructor options (``--weights``)."""
    best = {"this": [math.inf] * len(recs), "other": [math.inf] * len(recs)}
    differ = []
    for _ in range(rounds):
        for i, rec in enumerate(recs):
            labels = {}
            for name, make in (("this", make_monitor), ("other", other)):
                monitor = make(kind, NOISE, **MONITOR_OPTIONS.get(kind, {}))
                t0 = time.perf_counter()
                labels[name] = run_monitor(monitor, rec.times, rec.poses, rec.forces, onset=False)
                best[name][i] = min(best[name][i], (time.perf_counter() - t0) / len(rec))
            if labels["this"] != labels["other"] and rec.source not in differ:
                differ.append(rec.source)
    n = sum(len(rec) for rec in recs)
    mean = {k: sum(t * len(rec) for t, rec in zip(v, recs)) / n for k, v in best.items()}
    return {"this_s": mean["this"], "other_s": mean["other"], "differ": differ}


def print_accuracy_bounds(
    bounds: list[tuple[str, int, list[float]]], monitor_rows: dict[str, list[tuple[str, dict]]]
) -> None:
    """Per simulated motion, the per-sample accuracy of the ideal detector (load cells and
    pose) at each z: right everywhere but while it waits for each true event (its
    delay); the samples are those fed to the monitors. Beside it, each monitor's."""
    z_head = "/".join(f"{z:g}" for z in BOUND_Z)
    names = list(monitor_rows)
    print(
        "\nper-sample accuracy of the ideal detector that expects nothing (right but while "
        f"it waits for each true event) at z = {z_head} σ, and each monitor's"
    )
    print(f"  {'motion':<46} {'ideal':>20} " + " ".join(f"{n:>10}" for n in names))
    scored = {n: dict(rows) for n, rows in monitor_rows.items()}
    for name, _n, accs in bounds:
        print(
            f"  {name:<46} {'/'.join(f'{a:.4f}' for a in accs):>20} "
            + " ".join(f"{scored[m][name]['accuracy']:>10.4f}" for m in names)
        )
    total = sum(n for _, n, _ in bounds)
    pooled = [sum(n * a[i] for _, n, a in bounds) / total for i in range(len(BOUND_Z))]
    mine = {m: sum(n * scored[m][name]["accuracy"] for name, n, _ in bounds) / total for m in names}
    print(
        f"  {'all motions':<46} {'/'.join(f'{a:.4f}' for a in pooled):>20} "
        + " ".join(f"{mine[m]:>10.4f}" for m in names)
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("recordings", nargs="*", help="more recordings (with truth) to score")
    parser.add_argument("--monitors", default="geometric,learned")
    parser.add_argument("--motions", type=int, default=4, help="simulated insertions")
    parser.add_argument(
        "--compare", metavar="MONITORS.py", help="another copy of the monitors module to time"
    )
    parser.add_argument("--rounds", type=int, default=3, help="alternating rounds (--compare)")
    parser.add_argument(
        "--bound",
        action="store_true",
        help="also print how soon an ideal detector could read each kind of event",
    )
    parser.add_argument("--weights", help="the learned monitor's weights (.npz)")
    parser.add_argument(
        "--every",
        type=int,
        default=1,
        metavar="N",
        help="feed the monitors every N-th 1 kHz sample only (5: the closed loop's sampling, "
        "a Process Monitor updated every 5 ms)",
    )
    args = parser.parse_args(argv)
    if args.every < 1:
        parser.error(f"--every must be at least 1, got {args.every}")
    if args.weights:
        MONITOR_OPTIONS["learned"] = {"path": args.weights}
    other = load_monitors_module(args.compare) if args.compare else None
    kinds = [k for k in args.monitors.split(",") if k]
    variants = [
        (-0.25, 0.030, 10.0),
        (-0.20, 0.025, 8.0),
        (-0.30, 0.035, 12.0),
        (-0.22, 0.032, 7.0),
        (-0.28, 0.028, 9.0),
        (-0.18, 0.030, 11.0),
    ]
    recs: list[Recording] = []
    plant_cost = []
    bound_rows: list[tuple] = []
    accuracy_bounds: list[tuple[str, int, list[float]]] = []
    for i, (tilt, squeeze, duration) in enumerate(variants[: args.motions]):
        name = f"insertion tilt={tilt:+.2f} squeeze={squeeze * 1e3:.0f}mm {duration:.0f}s"
        print(f"simulating {name}", file=sys.stderr)
        clean: list | None = [] if args.bound else None
        clean_poses: list | None = [] if args.bound else None
        rec, cost = simulate(
            name,
            duration=duration,
            tilt=tilt,
            squeeze=squeeze,
            seed=100 + i,
            noise=NOISE,
            true_forces=clean,
            true_poses=clean_poses,
        )
        recs.append(rec)
        plant_cost.append(cost)
        if clean is not None:
            rows = ideal_bounds(rec, np.array(clean), np.array(clean_poses))
            bound_rows += rows
            # What a monitor that expects nothing could reach, counted at the fed samples.
            fed = every_nth(rec, args.every).times if args.every > 1 else rec.times
            starts = [e.t for e in events(rec.times, rec.truth)]
            accuracy_bounds.append(
                (
                    name,
                    len(fed),
                    [
                        ideal_accuracy(fed, starts, [r[2][i] for r in rows])
                        for i in range(len(BOUND_Z))
                    ],
                )
            )
    print("simulating seated, held still 2 s", file=sys.stderr)
    still, cost = simulate(
        "seated, held still", duration=2.0, tilt=None, squeeze=0.0, seed=99, noise=NOISE
    )
    plant_cost.append(cost)
    hovers = []
    for k, gap in enumerate(HOVER_GAPS):
        print(f"simulating a hover {gap * 1e3:.2f} mm short of corner B", file=sys.stderr)
        path = hover_path(gap)
        hover, _ = simulate(
            f"hover {gap * 1e3:.2f} mm",
            duration=float(path[0][-1]),
            tilt=None,
            squeeze=0.0,
            seed=97 - k,
            noise=NOISE,
            path=path,
        )
        hovers.append((gap, hover))
    for path in args.recordings:
        rec = load_recording(path)
        if rec.truth is not None:
            recs.append(dc.replace(rec, source=Path(path).name))
    if args.every > 1:
        recs = [every_nth(r, args.every) for r in recs]
        still = every_nth(still, args.every)
        hovers = [(gap, every_nth(h, args.every)) for gap, h in hovers]
        print(f"\nmonitors fed every {args.every}th sample ({args.every} ms apart)")
    base = float(np.mean(plant_cost))
    print(f"\nplant simulation: {base * 1e6:.0f} µs of wall time per 1 ms sample (baseline)")
    simulated = len(variants[: args.motions])
    monitor_rows: dict[str, list[tuple[str, dict]]] = {}
    for kind in kinds:
        rows = [(rec.source, score(rec, kind)) for rec in recs]
        monitor_rows[kind] = rows[:simulated]
        # Held still: the monitor starts in the formation held (as one running since
        # before the hold); started in the task's start (no contact), its acquisition of
        # the seated spindle is one event more.
        still_score = score(still, kind, start=still.truth[0])
        acquired = score(still, kind)
        print(f"\n{kind} monitor")
        print(
            f"{'motion':<46} {'accuracy':>8} {'delay ms':>8} {'missed':>6} "
            f"{'spurious':>8} {'µs/sample':>9}"
        )
        for name, r in rows:
            d = "-" if r["delay_median_s"] is None else f"{r['delay_median_s'] * 1e3:.0f}"
            print(
                f"{name[:46]:<46} {r['accuracy']:>8.4f} {d:>8} {r['missed']:>6} "
                f"{r['spurious']:>8} {r['per_sample_s'] * 1e6:>9.1f}"
            )
        n = sum(r["samples"] for _, r in rows)
        acc = sum(r["accuracy"] * r["samples"] for _, r in rows) / n
        delays = [r["delay_median_s"] for _, r in rows if r["delay_median_s"] is not None]
        cost = np.mean([r["per_sample_s"] for _, r in rows])
        print(
            f"{'all motions':<46} {acc:>8.4f} "
            f"{(np.median(delays) * 1e3 if delays else float('nan')):>8.0f} "
            f"{sum(r['missed'] for _, r in rows):>6} "
            f"{sum(r['spurious'] for _, r in rows):>8} {cost * 1e6:>9.1f}"
        )
        print_per_event(rows)
        print(
            f"held still seated 2 s: accuracy {still_score['accuracy']:.4f}, "
            f"spurious events {still_score['spurious']} (started in no contact: "
            f"{acquired['spurious']}, accuracy {acquired['accuracy']:.4f}); monitor cost "
            f"per sample = {cost / base:.2f} × the plant's"
        )
        print(
            "hovering 2 s short of corner B (truth: "
            + ", ".join(f"{len(events(h.times, h.truth))}" for _, h in hovers)
            + " events): spurious events "
            + ", ".join(f"{score(h, kind)['spurious']} at {g * 1e3:.2f} mm" for g, h in hovers)
        )
        if other is not None:
            c = compare([*recs, still], kind, other, args.rounds)
            same = "yes" if not c["differ"] else "no: " + ", ".join(c["differ"])
            print(
                f"vs {args.compare}: {c['this_s'] * 1e6:.1f} µs/sample against "
                f"{c['other_s'] * 1e6:.1f} (best of {args.rounds} alternating rounds), "
                f"ratio {c['this_s'] / c['other_s']:.3f}; same formation at every sample: {same}"
            )
    if args.bound:
        print_bounds(bound_rows, monitor_rows)
        print_accuracy_bounds(accuracy_bounds, monitor_rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
