"""The learned Process Monitor: features, training, persistence, hysteresis, errors."""

from __future__ import annotations

import hashlib
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from hds_pbd.contact.formations import NO_CONTACT_ID, FormationCatalogue, load_spindle_catalogue
from hds_pbd.contact.geometry import TaskGeometry
from hds_pbd.contact.learned import (
    MLP,
    FeatureMap,
    LabelledSamples,
    LearnedMonitor,
    LearnedMonitorConfig,
    context_reference,
    default_weights_path,
    load_learned_monitor,
    recording_training_set,
    synthetic_training_set,
)
from hds_pbd.contact.learned.pipeline import HysteresisGrid, choose_hysteresis
from hds_pbd.contact.monitor_api import MonitorState, run_monitor
from hds_pbd.contact.monitors import GeometricMonitor, NoiseModel, make_monitor
from hds_pbd.demonstrator import default_demonstrations_dir
from hds_pbd.errors import InputError
from hds_pbd.recording import load_recording, make_recording, save_recording

# No contact, a-4 (head vertex on the left rebate floor), C-da, B-ab, and some of their
# neighbours: a handful of formations, some of them close in position.
SUBSET = ("2", "5", "7", "20", "38", "39", "44")


def sub_catalogue(ids: tuple[str, ...] = SUBSET) -> FormationCatalogue:
    """The shipped catalogue restricted to ``ids`` (and the events among them)."""
    cat = load_spindle_catalogue()
    keep = set(ids)
    return FormationCatalogue(
        formations=tuple(f for f in cat.formations if f.id in keep),
        events=tuple(e for e in cat.events if e[0] in keep and e[1] in keep),
        tol=cat.tol,
    )


@pytest.fixture(scope="module")
def small() -> tuple[FormationCatalogue, LabelledSamples, LabelledSamples, LearnedMonitor]:
    cat = sub_catalogue()
    train = synthetic_training_set(cat, poses_per_formation=30, draws_per_pose=4, seed=0)
    held = synthetic_training_set(cat, poses_per_formation=12, draws_per_pose=3, seed=1)
    monitor = LearnedMonitor.train(
        train, cat, hidden=(64, 48), epochs=30, seed=0, sources=("synthetic seed=0",)
    )
    return cat, train, held, monitor


def test_feature_shapes_and_one_sample_path() -> None:
    g = TaskGeometry()
    fm = FeatureMap(g, NoiseModel())
    n = len(g.primitives)
    assert fm.size == 2 * n + 2 * 8 + 4 + 8 == 252
    assert FeatureMap(g, NoiseModel(), context=False).size == 244
    rng = np.random.default_rng(3)
    poses = np.array([0.0, -0.05, 0.0, 0.01]) + rng.normal(0, [0.02, 0.02, 0.3, 0.005], (7, 4))
    forces = rng.normal(0, 3.0, (7, 4))
    prev_q, prev_f = poses + 1e-4, forces - 0.1
    x = fm.transform(poses, forces, prev_q, prev_f)
    assert x.shape == (7, 252) and x.dtype == np.float32
    assert np.all(np.isfinite(x))
    for k in range(7):
        np.testing.assert_array_equal(
            fm.features_one(poses[k], forces[k], prev_q[k], prev_f[k]), x[k]
        )
        # The distance block is the task geometry's signed distances in σ_d, clipped.
        ds, _ = g.distances_stacked(poses[k])
        np.testing.assert_allclose(
            x[k, :n], np.clip(ds[0] / fm.sigma_d, -4, 8), rtol=1e-5, atol=1e-4
        )
    # The temporal context: the pose and force changes since the previous sample.
    np.testing.assert_allclose(x[:, -4:], 0.1 * fm._inv_10sigma_f, rtol=1e-5)
    assert np.all(x[:, -8:-4] < 0)
    # No previous sample: no change.
    np.testing.assert_array_equal(fm.transform_one(poses[0], forces[0])[0, -8:], 0.0)
    # Zero force on both supports: no force components, and the "strong force" feature at
    # its floor.
    x0 = fm.transform_one(poses[0], np.zeros(4))[0]
    per_side = x0[2 * n : 2 * n + 16].reshape(2, 8)
    np.testing.assert_array_equal(per_side[:, :7], 0.0)
    np.testing.assert_array_equal(per_side[:, 7], -1.0)


def test_synthetic_samples_are_labelled_and_spread(small) -> None:
    cat, train, held, _ = small
    assert set(train.labels) == set(SUBSET)
    assert train.poses.shape == train.forces.shape == (len(train), 4)
    g = TaskGeometry()
    for fid in ("20", "44"):
        rows = [k for k, label in enumerate(train.labels) if label == fid]
        q = train.true_poses[rows]
        # Spread over the formation, not one pose.
        assert np.ptp(q[:, 0]) > 2e-3 or np.ptp(q[:, 2]) > 0.02
        # In contact: sunk in by up to about a millimetre (compliant contact), never apart.
        prims = cat.by_id(fid).primitives
        d, _ = g.distances(q)
        d = d[:, [g.index[p] for p in prims]]
        assert d.max() <= 1e-7 and d.min() >= -1.5e-3 and d.mean() < -1e-4
    exact = synthetic_training_set(
        cat, formations=["20"], poses_per_formation=5, draws_per_pose=1, overlap=(0.0, 0.0)
    )
    assert set(exact.labels) == {"20"} and len(exact) == 5
    d, _ = g.distances(exact.true_poses)
    np.testing.assert_allclose(d[:, g.index["a-4"]], 0.0, atol=1e-8)
    # Only the supports a formation touches carry force (before noise).
    nc = [k for k, label in enumerate(train.labels) if label == NO_CONTACT_ID]
    np.testing.assert_array_equal(train.true_forces[nc], 0.0)
    left_only = [k for k, label in enumerate(train.labels) if label == "20"]  # a-4
    np.testing.assert_array_equal(train.true_forces[left_only][:, 2:], 0.0)
    mags = np.hypot(train.true_forces[left_only, 0], train.true_forces[left_only, 1])
    assert mags.min() >= 0.5 - 1e-9 and mags.max() <= 8.0 + 1e-9


def test_small_training_reaches_the_geometric_monitor(small) -> None:
    cat, _, held, monitor = small
    truth = np.array(held.labels)
    learned = np.mean(np.array(monitor.predict(held.poses, held.forces)) == truth)
    geo = GeometricMonitor(catalogue=cat)
    geometric = np.mean(
        np.array([geo.best(p, f) or NO_CONTACT_ID for p, f in zip(held.poses, held.forces)])
        == truth
    )
    assert learned >= 0.95
    assert learned >= geometric


def test_training_is_deterministic(small) -> None:
    cat, train, held, _ = small
    a = LearnedMonitor.train(train, cat, hidden=(16,), epochs=2, seed=5)
    b = LearnedMonitor.train(train, cat, hidden=(16,), epochs=2, seed=5)
    c = LearnedMonitor.train(train, cat, hidden=(16,), epochs=2, seed=6)
    for wa, wb in zip(a.net.weights, b.net.weights):
        np.testing.assert_array_equal(wa, wb)
    assert not np.array_equal(a.net.weights[0], c.net.weights[0])


def test_save_load_round_trip(small, tmp_path) -> None:
    cat, _, held, monitor = small
    path = tmp_path / "m.npz"
    monitor.save(path)
    loaded = load_learned_monitor(path=path, catalogue=cat)
    assert loaded.ids == monitor.ids
    assert loaded.config == monitor.config
    assert loaded.noise == monitor.noise
    assert loaded.sources == ("synthetic seed=0",)
    assert loaded.predict(held.poses, held.forces) == monitor.predict(held.poses, held.forces)
    np.testing.assert_array_equal(
        loaded.probabilities(held.poses, held.forces),
        monitor.probabilities(held.poses, held.forces),
    )
    tuned = load_learned_monitor(path=path, catalogue=cat, confirm=7, margin=0.1)
    assert tuned.config == LearnedMonitorConfig(confirm=7, margin=0.1)
    # Another noise model is kept, but the features keep the training noise unless rescaled.
    other = NoiseModel(pose_std=(1e-4, 1e-4, 1e-3, 1e-4), force_std=0.08)
    kept = load_learned_monitor(other, path=path, catalogue=cat)
    assert kept.noise == other and kept.features.sigma_f == monitor.features.sigma_f == 0.2
    rescaled = load_learned_monitor(other, path=path, catalogue=cat, rescale=True)
    assert rescaled.features.sigma_f == 0.08


def test_hysteresis_on_a_noisy_constant_signal(small) -> None:
    _, _, held, monitor = small
    k = held.labels.index("20")
    rng = np.random.default_rng(11)
    n = 400
    noise = NoiseModel()
    poses = held.true_poses[k] + rng.normal(0, noise.pose_std, (n, 4))
    forces = held.true_forces[k] + rng.normal(0, noise.force_std, (n, 4))
    got = run_monitor(monitor, 0.002 * np.arange(n), poses, forces, onset=False)
    first = got.index("20")
    # One event, no sooner than ``confirm`` samples, then no chatter.
    assert first >= monitor.config.confirm - 1
    assert got[:first] == [NO_CONTACT_ID] * first
    assert got[first:] == ["20"] * (n - first)


def test_hysteresis_counts_consecutive_wins(small) -> None:
    cat, _, _, trained = small
    config = LearnedMonitorConfig(confirm=4, margin=0.0)
    monitor = LearnedMonitor(trained.net, trained.ids, cat, config=config)

    def run(winners: list[str]) -> list[MonitorState]:
        feed = iter(winners)
        monitor.vote = lambda current, pose, forces, previous=(): (next(feed), 0.5)  # type: ignore[method-assign]
        state, out = monitor.initial_state(), []
        for t in range(len(winners)):
            state = monitor.step(state, 0.002 * t, np.zeros(4), np.zeros(4))
            out.append(state)
        return out

    # a-4 neighbours no contact: 4 consecutive wins; an interruption restarts the count.
    states = run(["20"] * 3 + ["2"] + ["20"] * 4)
    assert [s.current for s in states] == ["2"] * 7 + ["20"]
    assert states[2].candidate == "20" and states[2].count == 3 and states[3].count == 0
    assert states[-1].since == pytest.approx(0.014)
    # Formation 44 is not a neighbour of no contact: twice as many.
    assert ("2", "44") not in cat.events
    states = run(["44"] * 8)
    assert [s.current for s in states] == ["2"] * 7 + ["44"]


def test_sure_wins_are_accepted_sooner(small) -> None:
    cat, _, _, trained = small
    config = LearnedMonitorConfig(confirm=4, margin=0.0, sure_confirm=2, sure_margin=0.9)
    monitor = LearnedMonitor(trained.net, trained.ids, cat, config=config)

    def run(votes: list[tuple[str, float]]) -> list[str]:
        feed = iter(votes)
        monitor.vote = lambda current, pose, forces, previous=(): next(feed)  # type: ignore[method-assign]
        state, out = monitor.initial_state(), []
        for t in range(len(votes)):
            state = monitor.step(state, 0.005 * t, np.zeros(4), np.zeros(4))
            out.append(state.current)
        return out

    # Two sure wins suffice; an unsure win among them restarts the sure count only.
    assert run([("20", 0.95)] * 2) == ["2", "20"]
    assert run([("20", 0.95), ("20", 0.5), ("20", 0.95), ("20", 0.5)]) == ["2"] * 3 + ["20"]
    # Not a neighbour: twice as many sure wins.
    assert run([("44", 0.95)] * 4) == ["2"] * 3 + ["44"]


def test_a_challenger_must_win_by_the_margin(small) -> None:
    cat, _, _, trained = small
    # A net whose output ignores its input: a-4 at 0.55, no contact at 0.45.
    ids = trained.ids
    bias = np.full(len(ids), -30.0, dtype=np.float32)
    bias[ids.index("20")], bias[ids.index("2")] = np.log(0.55), np.log(0.45)
    size = trained.features.size
    net = MLP([np.zeros((size, len(ids)), np.float32)], [bias], np.zeros(size), np.ones(size))
    poses, forces = np.zeros((10, 4)), np.zeros((10, 4))
    times = 0.001 * np.arange(10)
    for margin, expected in ((0.0, ["2"] * 3 + ["20"] * 7), (0.2, ["2"] * 10)):
        config = LearnedMonitorConfig(confirm=4, margin=margin)
        monitor = LearnedMonitor(net, ids, cat, config=config)
        assert run_monitor(monitor, times, poses, forces, onset=False) == expected


def test_missing_and_corrupt_weights_are_refused(tmp_path) -> None:
    missing = tmp_path / "nowhere.npz"
    with pytest.raises(InputError) as e:
        load_learned_monitor(path=missing)
    assert str(e.value) == (
        f"{missing}: learned monitor weights not found "
        "(train them with scripts/train_learned_monitor.py)"
    )
    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(b"not a zip file at all")
    with pytest.raises(InputError, match="garbage.npz: learned monitor weights are corrupt"):
        load_learned_monitor(path=garbage)
    partial = tmp_path / "partial.npz"
    np.savez(partial, format_version=np.array(1), n_layers=np.array(2))
    with pytest.raises(InputError, match="partial.npz: .* have format 1, expected 2"):
        load_learned_monitor(path=partial)
    np.savez(partial, format_version=np.array(2), n_layers=np.array(2))
    with pytest.raises(InputError, match="partial.npz: learned monitor weights are corrupt"):
        load_learned_monitor(path=partial)


def test_weights_that_do_not_fit_the_catalogue_are_refused(small, tmp_path) -> None:
    cat, _, _, monitor = small
    path = tmp_path / "m.npz"
    monitor.save(path)
    other = sub_catalogue(("2", "5"))
    with pytest.raises(InputError, match="name formations the catalogue lacks"):
        load_learned_monitor(path=path, catalogue=other)


def test_shipped_weights_cover_the_catalogue() -> None:
    path = default_weights_path()
    assert path.stat().st_size < 1024 * 1024
    monitor = make_monitor("learned")
    assert monitor.name == "learned"
    assert monitor.ids == tuple(f.id for f in load_spindle_catalogue().formations)
    # The seated witness with support forces on both rebate floors, and no contact.
    cat = load_spindle_catalogue()
    seated = np.array(cat.by_id("1").witness)
    assert monitor.best(np.array(cat.by_id("2").witness), np.zeros(4)) == NO_CONTACT_ID
    assert monitor.best(seated, np.array([-3.0, 0.0, 3.0, 0.0])) == "1"


def test_recorded_demonstrations_join_the_training_set(small) -> None:
    cat, train, _, _ = small
    k = train.labels.index("20")
    rec = make_recording(
        [0.0, 0.002, 0.004],
        np.repeat(train.poses[k][None], 3, 0),
        np.repeat(train.forces[k][None], 3, 0),
        truth=["2", "20", "20"],
    )
    samples = recording_training_set([rec])
    assert samples.labels == ("2", "20", "20") and samples.poses.shape == (3, 4)
    both = LabelledSamples.concatenate([train, samples])
    assert len(both) == len(train) + 3 and both.labels[-3:] == ("2", "20", "20")
    assert LearnedMonitor.train(both, cat, hidden=(8,), epochs=1).ids == SUBSET
    no_truth = make_recording([0.0, 1.0], np.zeros((2, 4)), np.zeros((2, 4)), source="r.csv")
    with pytest.raises(InputError, match="r.csv: a training recording needs a truth column"):
        recording_training_set([no_truth])
    bad = make_recording([0.0, 1.0], np.zeros((2, 4)), np.zeros((2, 4)), truth=["2", "99"])
    with pytest.raises(InputError, match="not a formation id"):
        LearnedMonitor.train(recording_training_set([bad]), cat, epochs=1)


def test_recordings_are_augmented_with_noise_and_calibration_offsets() -> None:
    n = 50
    t = 0.005 * np.arange(n)
    true_q = np.column_stack([np.linspace(0, 0.01, n), np.full(n, -0.05), np.zeros(n), np.zeros(n)])
    noise = {"pose_std": [5e-4, 5e-4, 2e-3, 2e-4], "force_std": 0.05}
    extras = {
        c: true_q[:, k] for k, c in enumerate(("truth_x", "truth_y", "truth_theta", "truth_delta"))
    }
    rec = make_recording(
        t, true_q + 1e-4, np.ones((n, 4)), truth=["2"] * n, header={"noise": noise}, extras=extras
    )
    one = recording_training_set([rec])
    np.testing.assert_array_equal(one.poses, rec.poses)
    # The temporal context is the previous sample (the first one's is itself).
    np.testing.assert_array_equal(one.previous_poses[1:], rec.poses[:-1])
    np.testing.assert_array_equal(one.previous_poses[0], rec.poses[0])
    many = recording_training_set([rec], draws=40, offset=2e-3, offset_fraction=0.5, seed=1)
    assert len(many) == 40 * n and set(many.labels) == {"2"}
    again = recording_training_set([rec], draws=40, offset=2e-3, offset_fraction=0.5, seed=1)
    np.testing.assert_array_equal(many.poses, again.poses)
    q = many.poses.reshape(40, n, 4)
    np.testing.assert_array_equal(q[0], rec.poses)
    # Fresh noise of the declared size around the true pose, plus a constant offset in x, y.
    shift = (q[1:] - true_q).mean(axis=1)
    resid = q[1:] - true_q - shift[:, None, :]
    assert 3e-4 < resid[..., 0].std() < 7e-4 and 1e-3 < resid[..., 2].std() < 3e-3
    offset = np.abs(shift[:, :2]).max(axis=1) > 5e-4
    assert 5 <= offset.sum() <= 34 and np.abs(shift[:, :2]).max() <= 2.2e-3
    np.testing.assert_allclose(shift[:, 2:], 0.0, atol=1e-3)


def test_sample_weights_steer_training(small) -> None:
    cat, train, _, _ = small
    # Weight 0 on every a-4 sample: the net never learns to say a-4.
    w = np.array([0.0 if label == "20" else 1.0 for label in train.labels])
    m = LearnedMonitor.train(replace(train, weights=w), cat, hidden=(32,), epochs=5, seed=0)
    rows = [k for k, label in enumerate(train.labels) if label == "20"]
    assert "20" not in set(m.predict(train.poses[rows], train.forces[rows]))
    with pytest.raises(ValueError, match="sample weights"):
        LearnedMonitor.train(replace(train, weights=0 * w), cat, hidden=(8,), epochs=1)


def test_neighbours_only_restricts_the_winner(small) -> None:
    cat, _, _, trained = small
    ids = trained.ids
    # A net that always says formation 44 (not a neighbour of no contact) over a-4.
    bias = np.full(len(ids), -30.0, dtype=np.float32)
    bias[ids.index("44")], bias[ids.index("20")] = 5.0, 0.0
    size = trained.features.size
    net = MLP([np.zeros((size, len(ids)), np.float32)], [bias], np.zeros(size), np.ones(size))
    poses, forces, times = np.zeros((20, 4)), np.zeros((20, 4)), 0.005 * np.arange(20)
    free = LearnedMonitor(net, ids, cat, config=LearnedMonitorConfig(confirm=2, margin=0.0))
    assert run_monitor(free, times, poses, forces, onset=False)[-1] == "44"
    config = LearnedMonitorConfig(confirm=2, margin=0.5, neighbours_only=True)
    held = LearnedMonitor(net, ids, cat, config=config)
    # Among no contact and its neighbours a-4 wins; from a-4, 44 is a neighbour.
    assert ("2", "20") in cat.events and ("20", "44") in cat.events
    got = run_monitor(held, times, poses, forces, onset=False)
    assert got[:1] == ["2"] and "20" in got and got[-1] == "44"


def test_step_keeps_the_sample_for_the_temporal_context(small) -> None:
    _, _, held, monitor = small
    state = monitor.initial_state()
    assert state.filtered == ()
    state = monitor.step(state, 0.0, held.poses[0], held.forces[0])
    assert state.filtered == (*held.poses[0].tolist(), *held.forces[0].tolist())
    # The fast one-sample logits equal the batch ones.
    x = monitor.features.transform(held.poses[:5], held.forces[:5])
    for k in range(5):
        np.testing.assert_allclose(
            monitor.net.logits_one(x[k]), monitor.net.logits(x[k : k + 1])[0], rtol=1e-4, atol=1e-3
        )


def test_scripts_run(tmp_path) -> None:
    root = Path(__file__).resolve().parents[1]
    out = tmp_path / "w.npz"
    demos = tmp_path / "demos"
    demos.mkdir()
    for k in range(2):
        save_recording(
            make_recording(
                0.005 * np.arange(6), np.zeros((6, 4)), np.zeros((6, 4)), truth=["2"] * 6
            ),
            demos / f"demo_{k:03d}.csv",
        )
    train = subprocess.run(
        [sys.executable, str(root / "scripts" / "train_learned_monitor.py"), "--out", str(out)]
        + ["--poses-per-formation", "2", "--draws-per-pose", "1", "--epochs", "1"]
        + ["--hidden", "8", "--held-out-poses", "1", "--demos", str(demos)]
        + ["--validation-every", "2", "--tune-confirm", "2", "3", "--tune-margin", "0"]
        + ["--tune-neighbours", "0", "--held-out", str(demos)],
        capture_output=True,
        text=True,
        check=True,
    )
    assert out.is_file() and "held-out synthetic" in train.stdout
    assert (
        "confirm 3 margin 0.00 neighbours_only 0 sure_confirm 2 sure_margin 0.90:" in train.stdout
    )
    assert "validation (1 recordings): accuracy" in train.stdout
    assert f"held-out {demos} geometric: accuracy" in train.stdout
    # Re-tuning the hysteresis of saved weights, no training.
    retuned = tmp_path / "w2.npz"
    tune = subprocess.run(
        [sys.executable, str(root / "scripts" / "train_learned_monitor.py"), "--out", str(retuned)]
        + ["--tune-only", str(out), "--validation-demos", str(demos), "--tune-confirm", "2", "5"]
        + ["--tune-margin", "0.5", "--tune-neighbours", "0", "--tune-sure", "0"]
        + ["--held-out-poses", "1"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "re-tuning" in tune.stdout and "on 2 validation recordings" in tune.stdout
    assert "confirm 5 margin 0.50" in tune.stdout
    np.testing.assert_array_equal(
        load_learned_monitor(path=retuned).net.weights[0],
        load_learned_monitor(path=out).net.weights[0],
    )
    rec = tmp_path / "r.csv"
    save_recording(
        make_recording(
            [0.0, 0.001, 0.002], np.zeros((3, 4)), np.zeros((3, 4)), truth=["2", "2", "2"]
        ),
        rec,
    )
    bench = subprocess.run(
        [sys.executable, str(root / "scripts" / "bench_monitors.py"), "--weights", str(out)]
        + ["--poses", "1", "--draws", "1", "--sequences", "2", "--dwell", "6"]
        + ["--still", "2", "--still-s", "0.01", "--recording", str(rec)],
        capture_output=True,
        text=True,
        check=True,
    )
    lines = bench.stdout.splitlines()
    assert any(line.startswith("geometric ") for line in lines)
    assert any(line.startswith("learned ") for line in lines)
    assert "learned / geometric" in bench.stdout
    assert any(line.startswith("r.csv ") for line in lines)


def test_context_reference_by_hand() -> None:
    v = np.array([[0.0], [1.0], [2.0], [3.0]])
    # alpha = 1: the previous sample (the first compared with itself).
    np.testing.assert_array_equal(context_reference(v, 1.0), [[0.0], [0.0], [1.0], [2.0]])
    # alpha = 0.5: r1 = 0.5 0 + 0.5 0, r2 = 0.5 0 + 0.5 1, r3 = 0.5 0.5 + 0.5 2.
    np.testing.assert_allclose(context_reference(v, 0.5), [[0.0], [0.0], [0.5], [1.25]])
    with pytest.raises(ValueError, match="context_alpha"):
        recording_training_set([], context_alpha=0.0)
    with pytest.raises(ValueError, match="context_alpha"):
        synthetic_training_set(sub_catalogue(("2", "5")), poses_per_formation=1, context_alpha=2)


def test_step_keeps_an_exponential_context_and_the_weights_keep_alpha(small, tmp_path) -> None:
    """With ``context_alpha`` < 1 the state carries the running average that
    :func:`context_reference` gives for the series, and the weights file keeps alpha."""
    cat, _, held, monitor = small
    averaged = LearnedMonitor(
        monitor.net, monitor.ids, cat, monitor.noise, monitor.config, context_alpha=0.25
    )
    q, f = held.poses[:6], held.forces[:6]
    reference = context_reference(np.hstack([q, f]), 0.25)
    state = averaged.initial_state()
    for k in range(6):
        if k:
            np.testing.assert_allclose(state.filtered, reference[k], rtol=0, atol=1e-12)
        state = averaged.step(state, 0.001 * k, q[k], f[k])
    path = tmp_path / "a.npz"
    averaged.save(path)
    assert load_learned_monitor(path=path, catalogue=cat).context_alpha == 0.25
    # The shipped weights: the context against a 25 ms average at 200 Hz.
    assert load_learned_monitor().context_alpha == 0.2
    # A file written before alpha existed reads as before it.
    with np.load(path) as data:
        old = {k: data[k] for k in data.files if k != "context_alpha"}
    np.savez(tmp_path / "old.npz", **old)
    assert load_learned_monitor(path=tmp_path / "old.npz", catalogue=cat).context_alpha == 1.0


def test_weights_that_read_blocks_or_sensor_noise_are_refused(small, tmp_path) -> None:
    """A file that reads the sensors in blocks or takes their noise as features is refused
    naming the file and the value; one that declares neither (0 and off) reads as usual."""
    cat, _, held, monitor = small
    path = tmp_path / "m.npz"
    monitor.save(path)
    with np.load(path) as data:
        saved = {k: data[k] for k in data.files}
    plain = tmp_path / "plain.npz"
    np.savez(plain, **saved, block_s=np.array(0.0), sensor=np.array(False))
    loaded = load_learned_monitor(path=plain, catalogue=cat)
    assert loaded.predict(held.poses, held.forces) == monitor.predict(held.poses, held.forces)
    blocks = tmp_path / "blocks.npz"
    np.savez(blocks, **saved, block_s=np.array(0.005))
    with pytest.raises(InputError) as e:
        load_learned_monitor(path=blocks, catalogue=cat)
    assert str(e.value).startswith(f"{blocks}: block_s = 0.005: learned monitor weights read")
    sensed = tmp_path / "sensed.npz"
    np.savez(sensed, **saved, sensor=np.array(True))
    with pytest.raises(InputError, match=r"sensed.npz: sensor = True: .* sensors' noise"):
        load_learned_monitor(path=sensed, catalogue=cat)


def test_tuning_on_recordings_of_another_noise_keeps_the_training_noise(small, tmp_path) -> None:
    """Tuning on recordings whose header declares another noise leaves the monitor's noise,
    so that the saved weights scale their features as in training."""
    cat, _, held, trained = small
    monitor = LearnedMonitor(trained.net, trained.ids, cat, trained.noise)
    k = held.labels.index("20")
    n = 40
    demo = {"pose_std": [5e-4, 5e-4, 2e-3, 2e-4], "force_std": 0.05}
    rec = make_recording(
        0.005 * np.arange(n),
        np.repeat(held.poses[k][None], n, 0),
        np.repeat(held.forces[k][None], n, 0),
        truth=["20"] * n,
        header={"noise": demo},
    )
    grid = HysteresisGrid(confirm=(2, 3), margin=(0.0,), neighbours_only=(False,))
    choose_hysteresis(monitor, [rec], grid)
    assert monitor.noise == trained.noise
    monitor.save(tmp_path / "tuned.npz")
    back = load_learned_monitor(path=tmp_path / "tuned.npz", catalogue=cat)
    assert back.features.sigma_f == trained.features.sigma_f == 0.2


def test_synthetic_context_noise_is_the_averages() -> None:
    cat = sub_catalogue(("2", "5", "7"))
    full = synthetic_training_set(cat, poses_per_formation=40, draws_per_pose=4, seed=2)
    averaged = synthetic_training_set(
        cat, poses_per_formation=40, draws_per_pose=4, seed=2, context_alpha=0.05
    )
    ratio = np.std(averaged.previous_poses - averaged.true_poses) / np.std(
        full.previous_poses - full.true_poses
    )
    assert ratio == pytest.approx(np.sqrt(0.05 / 1.95), rel=0.1)


#: sha256 of the shipped learned monitor's full state after every sample of each bundled
#: demonstration (the monitor expecting the header's noise): ``repr`` of (current,
#: candidate, count, since, evidence, filtered), one line per sample. Recorded for the
#: weights shipped since 2026-12-22 (context against a 25 ms average): a faster step must
#: read the same.
LEARNED_STATES_SHA256 = {
    "demo1.csv": "a9d6796069245b0539a4b5783e70982c0c887061c2551c82400c8b79081ee8dd",
    "demo2.csv": "25c49bd6090a0edcf0caa15aa6800ea9e1c18d209a7edcaae0266820574f0a57",
    "demo3.csv": "3ce07b85cce58aa8ea2deab73ccc36270a20b81e6d912936eda1754ae36b602b",
    "demo4.csv": "709993e6e86702b8e0c70faf3d4b4151cbd2d1e627fc0da9a7666412d3915746",
    "demo5.csv": "afbd9cf002a7d263eefbdd36c73e7521cc2fc7db54e0e89838091080d18c68de",
    "demo6.csv": "fa1af41c8e384b6f0408f46738d423b5a5418a85cc25b21bddd6dbed64d4ce52",
}


def _states(monitor: LearnedMonitor, times, poses, forces) -> tuple[str, list[tuple[int, str]]]:
    """The digest of every state (see :data:`LEARNED_STATES_SHA256`) and the events
    (sample index, formation entered)."""
    state, rows, changes = monitor.initial_state(), [], []
    for k, t in enumerate(times):
        before = state.current if k else None
        state = monitor.step(state, float(t), poses[k], forces[k])
        fields = (state.current, state.candidate, state.count, state.since, state.evidence)
        rows.append(repr((*fields, state.filtered)))
        if state.current != before:
            changes.append((k, state.current))
    return hashlib.sha256("\n".join(rows).encode()).hexdigest(), changes


def test_learned_states_on_the_bundled_demonstrations_unchanged() -> None:
    """Regression: the shipped learned monitor's every state on the bundled demonstrations."""
    paths = sorted(default_demonstrations_dir().glob("demo*.csv"))
    assert [p.name for p in paths] == sorted(LEARNED_STATES_SHA256)
    for path in paths:
        rec = load_recording(path)
        monitor = make_monitor("learned", rec.header.get("noise"))
        digest, changes = _states(monitor, rec.times, rec.poses, rec.forces)
        assert digest == LEARNED_STATES_SHA256[path.name], path.name
        if path.name == "demo2.csv":
            assert changes == [
                (0, "2"),
                (637, "33"),
                (642, "62"),
                (1119, "20"),
                (1147, "61"),
                (1330, "1"),
            ]
