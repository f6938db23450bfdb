"""The learned monitor of a built task other than the spindle: its features per primitive
and per load cell (the peg in hole's one), its training set, and the weights a task
directory holds."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hds_pbd.cli import main
from hds_pbd.contact.formations import NO_CONTACT_ID, SEATED_ID
from hds_pbd.contact.learned import (
    FeatureMap,
    LearnedMonitor,
    contact_forces,
    load_learned_monitor,
    synthetic_training_set,
)
from hds_pbd.contact.noise import NoiseModel
from hds_pbd.contact.task_build import build_task
from hds_pbd.contact.task_contact import (
    TaskContact,
    load_task_contact,
    make_task_monitor,
    monitor_kind,
    task_monitor_weights,
)
from hds_pbd.demonstration.waypoints import bundled_sketch_path
from hds_pbd.errors import InputError
from hds_pbd.task_model import bundled_task_model_path

PEG = bundled_task_model_path("peg_in_hole")
STRAIGHT_IN = str(bundled_sketch_path("peg_in_hole", "straight-in"))


@pytest.fixture(scope="module")
def peg(tmp_path_factory):
    """The peg's task directory, built with 5 seed poses per primitive (a few s)."""
    directory = tmp_path_factory.mktemp("peg") / "task"
    build_task(PEG, directory, n_seeds=5, seed=0)
    return directory, load_task_contact(directory)


def test_peg_features_are_per_primitive_and_per_load_cell(peg):
    _, contact = peg
    g = contact.geometry
    noise = NoiseModel(pose_std=(5e-4, 5e-4, 2e-3, 0.0), force_std=0.05)
    fm = FeatureMap(g, noise)
    n = len(g.primitives)
    # 72 primitives, one load cell (8 force features), the pose, the context (4 + 2).
    assert (n, fm.n_cells, fm.n_forces) == (72, 1, 2)
    assert fm.size == 2 * 72 + 8 + 4 + 6 == 162
    assert FeatureMap(g, noise, context=False).size == 156
    rng = np.random.default_rng(4)
    poses = np.array(g.goal_pose) + rng.normal(0.0, [3e-3, 3e-3, 0.05, 0.0], (6, 4))
    forces = rng.normal(0.0, 2.0, (6, 2))
    x = fm.transform(poses, forces, poses - 1e-4, forces + 0.2)
    assert x.shape == (6, 162) and np.all(np.isfinite(x))
    sigma_d = math.sqrt(5e-4**2 + 5e-4**2 + (0.03 * 2e-3) ** 2) + 1e-4  # half-length 30 mm
    assert fm.sigma_d == pytest.approx(sigma_d, rel=1e-12)
    for k in range(6):
        ds, _ = g.distances_stacked(poses[k])
        np.testing.assert_allclose(x[k, :n], np.clip(ds[0] / sigma_d, -4, 8), atol=1e-4)
        # The contact point's distance from its edge's nearer end: a part vertex on the
        # hole's 21 mm bottom, and the block's lip corner on the peg's 60 mm side ab.
        for label, length in (("b-bottom", 0.021), ("lip_right-ab", 0.060)):
            i = g.index[label]
            s = ds[1, i]
            near = min(s, 1.0 - s) * length / sigma_d
            assert x[k, n + i] == pytest.approx(np.clip(near, -4, 4), abs=1e-4)
        # The load cell's force by hand: components in 10 σ_f, in the peg's frame.
        fx, fy = forces[k]
        th = poses[k, 2]
        f10 = 10 * 0.05
        block = x[k, 2 * n : 2 * n + 8]
        np.testing.assert_allclose(block[:2], [fx / f10, fy / f10], rtol=1e-5)
        rotated = [math.cos(th) * fx + math.sin(th) * fy, math.cos(th) * fy - math.sin(th) * fx]
        np.testing.assert_allclose(block[2:4], np.array(rotated) / f10, rtol=1e-5)
        assert block[6] == pytest.approx(math.tanh(math.hypot(fx, fy) / 0.15), rel=1e-5)
    # The context: the pose changes, then the force change of the load cell.
    np.testing.assert_allclose(x[:, -2:], -0.2 / f10, rtol=1e-5)
    assert np.all(x[:, -6:-4] > 0)
    # One sample and the batch agree; no previous sample, no change.
    np.testing.assert_array_equal(fm.features_one(poses[0], forces[0], poses[0] - 1e-4,
                                                  forces[0] + 0.2), x[0])  # fmt: skip
    np.testing.assert_array_equal(fm.transform_one(poses[0], forces[0])[0, -6:], 0.0)


def test_peg_synthetic_samples_carry_the_block_force(peg):
    _, contact = peg
    g, cat = contact.geometry, contact.catalogue
    rng = np.random.default_rng(0)
    goal = np.array(g.goal_pose)
    seated = cat.formations[0]
    f = contact_forces(g, goal, seated.members[0], rng)
    assert f.shape == (2,)  # the block's x, y
    # Each contact pushes 0.5-8 N inside its friction cone: at most two of them.
    assert 0.0 < math.hypot(*f) <= 2 * 8.0
    samples = synthetic_training_set(
        cat, geometry=g, poses_per_formation=4, draws_per_pose=1, seed=3
    )
    assert samples.forces.shape == samples.true_forces.shape == (len(samples), 2)
    free = [k for k, label in enumerate(samples.labels) if label == NO_CONTACT_ID]
    touching = [k for k, label in enumerate(samples.labels) if label != NO_CONTACT_ID]
    np.testing.assert_array_equal(samples.true_forces[free], 0.0)
    mags = np.hypot(*samples.true_forces[touching].T)
    assert mags.min() > 0.0
    # The free part starts from the task's own start pose, not the spindle's.
    assert np.any(np.abs(samples.true_poses[free, 2] - math.pi / 2) < 0.5)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A small peg build, its learned monitor trained by the command on one sketch with
    two seeds (0 trains, 1 validates) and one epoch (about 25 s)."""
    directory = tmp_path_factory.mktemp("trained") / "task"
    build_task(PEG, directory, n_seeds=5, seed=0)
    argv = ["task", "train-monitor", str(directory), "--seeds", "2", "--epochs", "1"]
    assert main([*argv, "--jobs", "1", "--sketch", STRAIGHT_IN, "--quiet"]) == 0
    return directory


def test_train_monitor_writes_the_weights_and_what_they_were_trained_on(trained, capsys):
    weights = task_monitor_weights(trained)
    assert weights == trained / "monitor" / "weights.npz" and weights.is_file()
    record = json.loads((trained / "monitor" / "training.json").read_text())
    assert record["task"] == "peg_in_hole"
    assert [s["strategy"] for s in record["sketches"]] == ["straight-in"]
    assert record["seeds"] == {"training": [0], "validation": [1]}
    assert record["epochs"] == 1 and record["options"]["epochs"] == 1
    counts = record["counts"]
    assert (counts["training_recordings"], counts["validation_recordings"]) == (1, 1)
    assert counts["features"] == 162  # the peg's 72 primitives and one load cell
    # Synthetic samples (4 draws of up to 120 poses a formation) and 3 copies of the one
    # training demonstration.
    assert counts["training_samples"] > 3 * counts["training_recording_samples"]
    for kind in ("learned", "geometric"):
        assert 0.0 <= record["validation"][kind]["accuracy"] <= 1.0
        assert record["validation"][kind]["recordings"] == 1
    with open(trained / "build.json") as f:
        assert record["model_sha256"] == json.load(f)["model_sha256"]
    # The weights name their task: the spindle's geometry refuses them.
    with pytest.raises(InputError, match="trained on the peg_in_hole task, not 'spindle'"):
        load_learned_monitor(path=weights)


def test_a_trained_task_directory_gives_the_learned_monitor(trained, capsys):
    contact = load_task_contact(trained)
    # Trained weights for the directory's formations: the default, and asked for.
    assert monitor_kind(None, contact) == monitor_kind("learned", contact) == "learned"
    assert monitor_kind("geometric", contact) == "geometric"
    monitor = make_task_monitor("learned", None, contact)
    assert isinstance(monitor, LearnedMonitor)
    assert monitor.geometry.task.name == "peg_in_hole" and monitor.features.n_cells == 1
    # A held-out demonstration (a seed not trained on) through the command line.
    rec = trained.parent / "straight-in-9000.csv"
    argv = ["demonstrate", "--task", str(trained), "--waypoints", STRAIGHT_IN, "--seed", "9000"]
    assert main([*argv, "--out", str(rec), "--quiet"]) == 0
    capsys.readouterr()
    for asked in ([], ["--monitor", "learned"]):
        code = main(["monitor", str(rec), "--task", str(trained), *asked, "--json"])
        out, err = capsys.readouterr()
        assert code == 0, err
        report = json.loads(out)
        assert report["monitor"] == "learned"
        assert report["path"][0] == NO_CONTACT_ID and report["path"][-1] == SEATED_ID
        assert report["accuracy"] > 0.9


def test_weights_of_another_build_are_refused_and_not_the_default(trained, tmp_path):
    rebuilt = tmp_path / "rebuilt"
    shutil.copytree(trained, rebuilt)
    with open(rebuilt / "formations.json", "a") as f:
        f.write("\n")  # another build's catalogue: its SHA-256 differs from the record's
    contact = load_task_contact(rebuilt)
    assert monitor_kind(None, contact) == "geometric"
    with pytest.raises(InputError) as info:
        monitor_kind("learned", contact)
    assert str(info.value).startswith(
        f"{rebuilt}/monitor/training.json: --monitor = 'learned': the learned monitor was "
        "trained on another build of the task's formations"
    )
    assert f"train it again with `hds-pbd task train-monitor {rebuilt}`" in str(info.value)


def test_learned_without_trained_weights_is_refused_naming_the_file(peg, capsys):
    directory, contact = peg
    weights = directory / "monitor" / "weights.npz"
    with pytest.raises(InputError) as info:
        monitor_kind("learned", contact)
    assert str(info.value) == (
        f"{weights}: --monitor = 'learned': no learned monitor is trained for the "
        f"peg_in_hole task (--task DIR): train it with `hds-pbd task train-monitor "
        f"{directory}`, or use the geometric monitor, the default then"
    )
    assert monitor_kind(None, contact) == monitor_kind("geometric", contact) == "geometric"
    # A contact made in memory has no directory to hold weights.
    memory = TaskContact(contact.geometry, contact.catalogue)
    with pytest.raises(InputError, match="task train-monitor DIR`"):
        monitor_kind("learned", memory)


def test_the_bundled_spindle_keeps_its_shipped_learned_monitor():
    assert monitor_kind(None, None) == monitor_kind("learned", None) == "learned"
    monitor = make_task_monitor("learned", None, None)
    shipped = load_learned_monitor()
    assert monitor.geometry.task.name == "spindle" and monitor.features.n_cells == 2
    assert monitor.features.size == 252
    for a, b in zip(monitor.net.weights, shipped.net.weights):
        np.testing.assert_array_equal(a, b)


def test_the_comparison_script_scores_both_monitors(trained, tmp_path):
    script = Path(__file__).resolve().parents[1] / "scripts" / "compare_task_monitors.py"
    out = tmp_path / "figures.json"
    argv = [str(trained), "--seeds", "1", "--seed0", "9001", "--jobs", "1"]
    done = subprocess.run(
        [sys.executable, str(script), *argv, "--sketch", STRAIGHT_IN, "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert [line.split()[:2] for line in done.stdout.splitlines()] == [
        ["straight-in", "learned"],
        ["straight-in", "geometric"],
        ["all", "learned"],
        ["all", "geometric"],
    ]
    figures = json.loads(out.read_text())
    assert figures["all"]["learned"]["recordings"] == 1
    for kind in ("learned", "geometric"):  # one sketch: "all" is its figures (timing aside)
        whole, one = dict(figures["all"][kind]), dict(figures["straight-in"][kind])
        whole.pop("us_per_sample"), one.pop("us_per_sample")
        assert whole == one and 0.0 <= whole["accuracy"] <= 1.0
