"""The learned monitor trained for the loop's sensors (1 kHz, 0.2 N): shipped weights,
its kind, and its numbers on an insertion it was not trained or tuned on."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from hds_pbd.contact.formations import NO_CONTACT_ID, load_spindle_catalogue
from hds_pbd.contact.learned import default_weights_path, weights_1khz_path
from hds_pbd.contact.monitor_api import MONITOR_KINDS, run_monitor
from hds_pbd.contact.monitors import make_monitor
from hds_pbd.metrics import accuracy, events, match_events

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def _scripts():
    sys.path.insert(0, str(SCRIPTS))
    import bench_monitor
    import simulate_insertions

    return bench_monitor, simulate_insertions


def test_the_kind_loads_the_1khz_weights() -> None:
    assert "learned-1khz" in MONITOR_KINDS
    path = weights_1khz_path()
    assert path.name == "learned_monitor_1khz.npz" and path != default_weights_path()
    assert path.stat().st_size < 1024 * 1024
    monitor = make_monitor("learned-1khz")
    assert monitor.name == "learned-1khz"
    cat = load_spindle_catalogue()
    assert monitor.ids == tuple(f.id for f in cat.formations)
    # Its features are scaled by the loop's noise, which it was trained at.
    assert monitor.features.noise.force_std == pytest.approx(0.2)
    seated = np.array(cat.by_id("1").witness)
    assert monitor.best(np.array(cat.by_id("2").witness), np.zeros(4)) == NO_CONTACT_ID
    assert monitor.best(seated, np.array([-3.0, 0.0, 3.0, 0.0])) == "1"


def test_insertion_parameters_are_seeded_and_in_range() -> None:
    _, sim = _scripts()
    assert sim.parameters(5000) == sim.parameters(5000)
    assert sim.parameters(5000) != sim.parameters(5001)
    for seed in range(5000, 5060):
        tilt, squeeze, duration = sim.parameters(seed)
        assert sim.TILT[0] <= tilt <= sim.TILT[1]
        assert sim.SQUEEZE[0] <= squeeze <= sim.SQUEEZE[1]
        assert duration in range(sim.DURATION[0], sim.DURATION[1] + 1)
    with pytest.raises(SystemExit):
        sim.main(["-n", "0", "--out", "unused"])


def test_reads_a_held_out_insertion_better_than_the_geometric_monitor() -> None:
    """Seed 9000 (7 s; the weights saw seeds 5000-5071): more accurate, quicker and with no
    more missed or spurious events than the geometric monitor on the same recording."""
    bench, sim = _scripts()
    tilt, squeeze, duration = sim.parameters(9000)
    rec, _ = bench.simulate(
        "held out", duration=duration, tilt=tilt, squeeze=squeeze, seed=9000, noise=bench.NOISE
    )
    scores = {}
    for kind in ("geometric", "learned-1khz"):
        labels = run_monitor(make_monitor(kind, bench.NOISE), rec.times, rec.poses, rec.forces)
        match = match_events(events(rec.times, rec.truth), events(rec.times, labels))
        scores[kind] = (accuracy(rec.truth, labels), match)
    acc_g, match_g = scores["geometric"]
    acc_l, match_l = scores["learned-1khz"]
    assert acc_l >= 0.98 and acc_l > acc_g
    assert match_l.median_delay_s is not None and match_l.median_delay_s < match_g.median_delay_s
    assert len(match_l.missed) <= len(match_g.missed)
    assert len(match_l.spurious) <= len(match_g.spurious)


def test_reads_a_held_out_demonstration_at_1khz_better_than_the_geometric_monitor() -> None:
    """A guided-head demonstration recorded at 1 kHz with the loop's noise, seed 7100 (the
    weights saw demonstrations of seeds 6000-6051): more accurate than the geometric monitor,
    with fewer spurious events."""
    sys.path.insert(0, str(SCRIPTS))
    from bench_demonstrations import LOOP_SENSORS

    from hds_pbd.demonstrator import demonstrate

    rec = demonstrate("head=guided,body=push-forward", 7100, **LOOP_SENSORS)
    scores = {}
    for kind in ("geometric", "learned-1khz"):
        monitor = make_monitor(kind, LOOP_SENSORS["noise"])
        labels = run_monitor(monitor, rec.times, rec.poses, rec.forces)
        match = match_events(events(rec.times, rec.truth), events(rec.times, labels))
        scores[kind] = (accuracy(rec.truth, labels), len(match.spurious))
    assert scores["learned-1khz"][0] > scores["geometric"][0]
    assert scores["learned-1khz"][1] < scores["geometric"][1]
