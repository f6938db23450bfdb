"""The geometric Process Monitor, the ground-truth labeller, and their LeafSystems."""

import hashlib
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from hds_pbd.contact.formations import load_spindle_catalogue
from hds_pbd.contact.geometry import TaskGeometry
from hds_pbd.contact.labelling import FormationLabeller
from hds_pbd.contact.monitor_api import MONITOR_KINDS, MonitorState, run_monitor
from hds_pbd.contact.monitors import (
    GeometricMonitor,
    NoiseModel,
    make_monitor,
)
from hds_pbd.demonstrator import default_demonstrations_dir
from hds_pbd.errors import InputError
from hds_pbd.plant.dimensions import DIMENSIONS
from hds_pbd.recording import load_recording
from hds_pbd.systems.process_monitor import ProcessMonitor

G = TaskGeometry()
SP, SU = DIMENSIONS.spindle, DIMENSIONS.supports
FLOOR = 0.5 * SU.gap + SU.rebate_depth
CAT = load_spindle_catalogue()
ID = {f.label: f.id for f in CAT.formations}
MONITOR = GeometricMonitor(CAT)


def head_on_floor(theta=0.0, delta=0.03):
    """Head on the left rebate floor, centred in the rebate; a clockwise tilt lifts d off it."""
    lever = SP.half_length - delta  # spindle origin to head face
    q = np.array([0.0, SU.rebate_center_y + lever * np.sin(theta), theta, delta])
    q[0] += -FLOOR - G.spindle_vertices(q)[[0, 3], 0].min()
    return q


def test_noise_model_and_make_monitor_errors():
    assert NoiseModel.from_dict(None) == NoiseModel()
    assert NoiseModel.from_dict({"force_std": 0.1}).force_std == 0.1
    with pytest.raises(InputError, match="pose_std must be 4 finite values"):
        NoiseModel.from_dict({"pose_std": [1, 2, 3]}, source="n.yaml")
    with pytest.raises(InputError, match="force_std must be finite"):
        NoiseModel.from_dict({"force_std": -1})
    with pytest.raises(InputError, match="--monitor = 'magic': unknown monitor"):
        make_monitor("magic")
    # Two kinds: the geometric baseline and the learned monitor.
    assert MONITOR_KINDS == ("geometric", "learned")
    with pytest.raises(InputError, match=r"choose geometric or learned\)"):
        make_monitor("magic")
    assert isinstance(make_monitor("geometric"), GeometricMonitor)


@pytest.mark.parametrize(
    ("pose", "forces", "expected"),
    [
        (DIMENSIONS.start_pose, [0, 0, 0, 0], "no contact"),
        (DIMENSIONS.goal_pose, [-1.5, 0, 1.5, 0], "seated"),
        (head_on_floor(), [-4.0, 0, 0, 0], "a-4+d-4"),
        (head_on_floor(theta=-0.02), [-4.0, 0.3, 0, 0], "a-4"),
    ],
)
def test_known_poses_and_forces(pose, forces, expected):
    fid = MONITOR.best(np.array(pose), np.array(forces, dtype=float))
    assert CAT.by_id(fid).label == expected


def test_force_picks_between_formations_the_pose_allows():
    q = head_on_floor(theta=-0.02)
    # The same pose, no force on the left support: the head only hovers at the floor.
    assert MONITOR.best(q, np.zeros(4)) == ID["no contact"]
    # Force on the support across the gap, which the spindle does not touch: no formation
    # explains it better than its own contacts, but a-4 still needs its floor force.
    scores = MONITOR.scores(q, np.array([-4.0, 0.0, 0.0, 0.0]))
    assert min(scores, key=scores.get) == ID["a-4"]
    assert scores[ID["a-4"]] < scores[ID["no contact"]] - 50


def test_hysteresis_holds_a_noisy_constant_signal():
    rng = np.random.default_rng(7)
    noise = NoiseModel()
    q = head_on_floor(theta=-0.02)
    n = 3000
    times = np.arange(n) * 1e-3
    poses = q + rng.normal(0, noise.pose_std, (n, 4))
    forces = np.array([-4.0, 0.3, 0.0, 0.0]) + rng.normal(0, noise.force_std, (n, 4))
    labels = run_monitor(MONITOR, times, poses, forces, onset=False)
    changes = [k for k in range(1, n) if labels[k] != labels[k - 1]]
    assert labels[-1] == ID["a-4"]
    assert len(changes) == 1  # no contact -> a-4 once, then no chatter
    # The change waits until the evidence reaches the threshold, each sample adding at
    # most evidence_cap (no contact and a-4 are neighbours).
    cfg = MONITOR.config
    assert changes[0] >= math.ceil(cfg.threshold / cfg.evidence_cap) - 1
    # Started in a-4 (a monitor running since before the series began): no event at all.
    started = run_monitor(MONITOR, times, poses, forces, start=ID["a-4"], onset=False)
    assert set(started) == {ID["a-4"]}


def test_step_keeps_state_immutable_and_filtered():
    s0 = MONITOR.initial_state()
    s1 = MONITOR.step(s0, 0.0, np.array(DIMENSIONS.start_pose), np.zeros(4))
    assert s0 == MonitorState(current=ID["no contact"]) and s1.current == s0.current
    assert len(s1.filtered) == 4 and s1.last_t == 0.0
    s2 = MONITOR.step(s1, 0.001, np.array(DIMENSIONS.start_pose) + [0.01, 0, 0, 0], np.zeros(4))
    a = 1 - math.exp(-0.001 / MONITOR.config.filter_tau)
    assert s2.filtered[0] == pytest.approx(DIMENSIONS.start_pose[0] + a * 0.01)


def test_recognised_path_on_a_default_demonstration():
    """Regression: demo2 of the default set, the monitor expecting its header's noise."""
    rec = load_recording(default_demonstrations_dir() / "demo2.csv")
    labels = run_monitor(
        make_monitor("geometric", rec.header["noise"]), *_signals(rec), onset=False
    )
    changes = [k for k in range(1, len(labels)) if labels[k] != labels[k - 1]]
    path = [CAT.by_id(labels[k]).label for k in [0, *changes]]
    assert path == ["no contact", "a-4+d-5", "a-4", "seated"]
    assert changes == [643, 1126, 1331]
    assert np.mean(np.array(labels) == rec.truth) == pytest.approx(0.8581, abs=1e-4)
    # The feasible member sets it keeps per set of candidate primitives change no answer.
    uncached = make_monitor("geometric", rec.header["noise"])
    uncached.feasible_cache_size = 1
    assert run_monitor(uncached, *_signals(rec), onset=False) == labels
    assert len(uncached._feasible) == 1


#: sha256 of each bundled demonstration's geometric-monitor labels (one per line), recorded
#: before the monitor variants were removed: the default geometric path reads the same.
GEOMETRIC_LABELS_SHA256 = {
    "demo1.csv": "294a95f813499ec8a7315610769d5e7ae1b7051b0117cdddbb79fbd05643b35c",
    "demo2.csv": "30280b65c6ea4939a4bf9b4d6a4e447d3bd05dbd3518ae71ef581902a9aebb92",
    "demo3.csv": "16df012a60556e24a01cd9b52396c5f4fa72fbd9da97fd8117f283a939ef69fd",
    "demo4.csv": "13eea2cf7c1ff42807176618a53693183778c229ad28a7c28fd2eb7e2aa5ad89",
    "demo5.csv": "cf40eb6b0a603b8d903901e12645cb7ceed18463eff0b271fc0ad220d3eed9be",
    "demo6.csv": "5ce5d683d659e6b1a49fbe3f42fb049ed7b052bc2262780babe076eadd7fae5b",
}


def test_geometric_labels_on_the_bundled_demonstrations_unchanged():
    """Regression: the geometric monitor, expecting each header's noise, labels every
    bundled demonstration sample for sample as it did before the variants were removed."""
    paths = sorted(default_demonstrations_dir().glob("demo*.csv"))
    assert [p.name for p in paths] == sorted(GEOMETRIC_LABELS_SHA256)
    for path in paths:
        rec = load_recording(path)
        labels = run_monitor(
            make_monitor("geometric", rec.header.get("noise")), *_signals(rec), onset=False
        )
        digest = hashlib.sha256("\n".join(labels).encode()).hexdigest()
        assert digest == GEOMETRIC_LABELS_SHA256[path.name], path.name


def _signals(rec):
    return rec.times, rec.poses, rec.forces


def test_labeller_on_known_poses():
    lab = FormationLabeller(CAT)
    assert lab.label(np.array(DIMENSIONS.goal_pose)) == ID["seated"]
    assert lab.label(np.array(DIMENSIONS.goal_pose), loaded_sides=[]) == ID["no contact"]
    assert lab.label(head_on_floor()) == ID["a-4+d-4"]
    sunk = head_on_floor(theta=-0.05) - [0.0012, 0, 0, 0]  # 1.2 mm of compliant overlap
    assert lab.label(sunk) == ID["a-4"]
    assert lab.label(np.array(DIMENSIONS.start_pose)) == ID["no contact"]
    assert lab.labels(np.array([DIMENSIONS.goal_pose, DIMENSIONS.start_pose])) == ["1", "2"]


def _monitor_diagram(pose, forces):
    builder = DiagramBuilder()
    pm = builder.AddNamedSystem("monitor", ProcessMonitor(MONITOR, period_s=0.001))
    src = builder.AddNamedSystem("pose", ConstantVectorSource(np.asarray(pose, dtype=float)))
    fl = builder.AddNamedSystem("left", ConstantVectorSource(np.asarray(forces[:2], float)))
    fr = builder.AddNamedSystem("right", ConstantVectorSource(np.asarray(forces[2:], float)))
    builder.Connect(src.get_output_port(), pm.GetInputPort("spindle_pose"))
    builder.Connect(fl.get_output_port(), pm.GetInputPort("left_force"))
    builder.Connect(fr.get_output_port(), pm.GetInputPort("right_force"))
    diagram = builder.Build()
    return diagram, pm, Simulator(diagram)


def test_process_monitor_system_ports_and_events():
    diagram, pm, sim = _monitor_diagram(head_on_floor(), [-4.0, 0.0, 0.0, 0.0])
    assert [pm.get_input_port(i).get_name() for i in range(3)] == [
        "spindle_pose",
        "left_force",
        "right_force",
    ]
    assert [pm.get_output_port(i).get_name() for i in range(2)] == ["formation", "events"]
    assert pm.GetInputPort("spindle_pose").size() == 4
    sim.Initialize()
    ctx = pm.GetMyContextFromRoot(sim.get_context())
    assert pm.GetOutputPort("formation").Eval(ctx) == ID["no contact"]
    sim.AdvanceTo(0.0015)
    assert pm.GetOutputPort("formation").Eval(ctx) == ID["no contact"]  # gathering evidence
    sim.AdvanceTo(0.05)
    assert pm.GetOutputPort("formation").Eval(ctx) == ID["a-4+d-4"]
    (event,) = pm.GetOutputPort("events").Eval(ctx)
    # Not a neighbour of no contact (two primitives at once): twice the threshold, reached
    # at evidence_cap per sample on so clear a signal.
    t, a, b = event
    assert (a, b) == (ID["no contact"], ID["a-4+d-4"])
    cfg = MONITOR.config
    samples = math.ceil(2 * cfg.threshold / cfg.evidence_cap)
    assert t == pytest.approx((samples - 1) * 1e-3, abs=1.5e-3)
    sim.AdvanceTo(0.2)
    assert len(pm.GetOutputPort("events").Eval(ctx)) == 1


def test_process_monitor_rejects_bad_period():
    with pytest.raises(ValueError, match="period_s must be > 0"):
        ProcessMonitor(MONITOR, period_s=0)


def test_ground_truth_from_the_simulator_contact_results():
    from hds_pbd.plant.builders import AddSpindleSensors, MakeSpindlePlant
    from hds_pbd.plant.config import load_plant_scenario
    from hds_pbd.systems.process_monitor import GroundTruthFormation

    goal = list(DIMENSIONS.goal_pose)
    scenario = load_plant_scenario("free_spindle_exact", scenario_text=f"{{initial_pose: {goal}}}")
    builder = DiagramBuilder()
    plant, _ = MakeSpindlePlant(scenario, builder)
    pose, _ = AddSpindleSensors(scenario, builder, plant)
    truth = builder.AddNamedSystem("truth", GroundTruthFormation(plant))
    builder.Connect(pose.GetOutputPort("true_pose"), truth.GetInputPort("true_pose"))
    builder.Connect(plant.get_contact_results_output_port(), truth.GetInputPort("contact_results"))
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = truth.GetMyContextFromRoot(sim.get_context())
    assert truth.GetOutputPort("formation").Eval(ctx) == ID["no contact"]  # sampled: t = 0
    sim.AdvanceTo(0.05)
    assert truth.GetOutputPort("formation").Eval(ctx) == ID["seated"]
    results = truth.GetInputPort("contact_results").Eval(ctx)
    assert truth.loaded_sides(results) == ["left", "right"]
    # The same label from outside the diagram, on the same inputs.
    assert truth.formation(truth.GetInputPort("true_pose").Eval(ctx), results) == ID["seated"]


def test_compose_monitor_script_writes_the_event_log(tmp_path):
    import os
    import subprocess

    import pandas as pd

    script = Path(__file__).resolve().parents[1] / "scripts" / "compose_monitor.py"
    log = tmp_path / "events.csv"
    done = subprocess.run(
        [
            sys.executable,
            str(script),
            "--duration",
            "3.5",
            "--log",
            str(log),
            "--render",
            str(tmp_path / "d.svg"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env=dict(os.environ, DRAKE_ALLOW_NETWORK="none"),
    )
    assert done.returncode == 0, done.stderr
    frame = pd.read_csv(log, dtype={"from": str, "to": str})
    assert list(frame.columns[:4]) == ["time", "from", "to", "label"]
    assert frame["from"].iloc[0] == ID["no contact"] and len(frame) >= 1
    assert (frame["time"].diff().dropna() > 0).all()
    assert "recognised: 2-" in done.stdout and "ground truth: 2-" in done.stdout


def test_bench_monitor_per_event_delays_and_early_detections():
    """The monitor benchmark's table by kind of event (``per_event``), on hand-made label
    series: one change read 3 samples late, one read 2 samples early (missed, and
    recognised early)."""
    from hds_pbd.contact.evaluation import per_event
    from hds_pbd.metrics import events, match_events

    times = np.arange(20) * 1e-3
    a, b, c = ID["no contact"], ID["a-4"], ID["a-4+d-4"]
    truth = [a] * 5 + [b] * 10 + [c] * 5
    read = [a] * 8 + [b] * 5 + [c] * 7
    match = match_events(events(times, truth), events(times, read))
    rows = per_event(match)
    assert [k for k, _, _ in rows] == ["no contact -> a-4", "a-4 -> a-4+d-4"]
    assert rows[0][1] == pytest.approx(3e-3) and not rows[0][2]
    assert rows[1][1] is None and rows[1][2]


def test_every_fifth_sample_is_the_loops_sampling():
    """every_nth(rec, 5) (bench_monitor.py --every 5): of 1 kHz samples (t = 1, 2, ...
    ms) the monitors read those at whole multiples of 5 ms, with their truth, as a Process
    Monitor updated every 5 ms reads the sensors."""
    from hds_pbd.contact.evaluation import every_nth
    from hds_pbd.recording import make_recording

    times = np.arange(1, 23) * 1e-3
    poses = np.outer(np.arange(22), np.ones(4)) * 1e-4
    truth = [ID["no contact"]] * 12 + [ID["a-4"]] * 10
    rec = make_recording(times, poses, poses, truth=truth, header={"seed": 1})
    out = every_nth(rec, 5)
    np.testing.assert_allclose(out.times, [0.005, 0.010, 0.015, 0.020])
    np.testing.assert_allclose(out.poses[:, 0], [4e-4, 9e-4, 14e-4, 19e-4])
    assert out.truth == [ID["no contact"]] * 2 + [ID["a-4"]] * 2
    assert out.header == {"seed": 1}


def test_bench_monitor_force_changes_never_understate_the_change():
    """scripts/bench_monitor.py --bound: the change at an event, from the last force before
    it and from the trend before it, whichever is larger."""
    from hds_pbd.contact.evaluation import force_changes

    # A step of (0.3, 0.4) N on the left support at sample 30, from rest: 0.5 N at once.
    forces = np.zeros((60, 4))
    forces[30:, :2] = (0.3, 0.4)
    assert np.allclose(force_changes(forces, 30, 10), 0.5)
    # A ramp of 0.01 N a sample that stops at sample 30: from the last force the change is
    # 0 (the force holds); from the trend it grows by 0.01 N a sample; the larger is taken.
    ramp = np.zeros((60, 4))
    ramp[:30, 2] = 0.01 * np.arange(30)
    ramp[30:, 2] = 0.29
    assert np.allclose(force_changes(ramp, 30, 5), 0.01 * np.arange(1, 6))
    # At the first sample there is nothing before: the change is the force itself.
    assert np.allclose(force_changes(forces[30:], 0, 3), 0.5)


def test_bench_monitor_ideal_bound_of_a_hand_made_onset():
    """The ideal detector's delays for a contact onset made by hand: a 0.5 N step at rest
    (noise 0.2 N): (k + 1) 6.25 >= z^2 first at 2, 3 and 4 samples for z = 3, 4, 5."""
    from hds_pbd.contact.evaluation import ideal_bounds
    from hds_pbd.recording import make_recording

    n, k0 = 80, 40
    times = np.arange(n) * 1e-3
    witness = np.array(CAT.by_id(ID["a-4"]).witness)
    poses = np.repeat(witness[None], n, 0)
    forces = np.zeros((n, 4))
    forces[k0:, :2] = (0.5, 0.0)
    truth = [ID["no contact"]] * k0 + [ID["a-4"]] * (n - k0)
    rec = make_recording(times, poses, forces, truth=truth)
    ((kind, force_only, with_pose, needed),) = ideal_bounds(rec, forces, poses)
    assert kind == "no contact -> a-4"
    assert force_only == pytest.approx([2e-3, 3e-3, 4e-3])
    # At the witness a-4 is at distance 0: 0.1 mm short of the threshold, a little evidence.
    assert all(p <= f for p, f in zip(with_pose, force_only))
    # 10 samples of 0.5 N read at z = 4: sqrt(10) 0.5 / 4 N of noise.
    assert needed == pytest.approx(np.sqrt(10) * 0.5 / 4)


def test_bench_monitor_hover_stops_short_of_the_corner():
    """scripts/bench_monitor.py's hovers: the commanded pose held for the last 2 s leaves
    edge ab the given gap from corner B, and the ground-truth labeller finds no primitive
    there."""
    from hds_pbd.demonstration.scripted import hover_path

    for gap in (0.7e-3, 0.15e-3):
        times, poses = hover_path(gap)
        assert times[-1] - times[-2] == pytest.approx(2.0)
        assert np.allclose(poses[-1], poses[-2])
        pose = np.r_[poses[-1], 0.0]
        d, _ = G.distances(pose[None])
        assert d[0, G.index["B-ab"]] == pytest.approx(gap, abs=1e-9)
        assert FormationLabeller().primitives(pose) == frozenset()
