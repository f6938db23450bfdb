"""The learned monitor of a built task other than the spindle: its features per primitive
and per load cell (the peg in hole's one), its training set, and the weights a task
directory holds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hds_pbd.contact.formations import NO_CONTACT_ID
from hds_pbd.contact.learned import FeatureMap, contact_forces, synthetic_training_set
from hds_pbd.contact.noise import NoiseModel
from hds_pbd.contact.task_build import build_task
from hds_pbd.contact.task_contact import load_task_contact
from hds_pbd.task_model import bundled_task_model_path

PEG = bundled_task_model_path("peg_in_hole")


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
