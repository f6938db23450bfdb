"""The support localiser: the offset filter by hand cases, and its LeafSystem in a Diagram."""

import math

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource, ConstantVectorSource

from hds_pbd.contact.formations import load_spindle_catalogue
from hds_pbd.contact.geometry import TaskGeometry
from hds_pbd.contact.localisation import (
    PRIOR_STD_M,
    OffsetEstimate,
    SupportOffsetEstimator,
    demonstrated_gaps,
)
from hds_pbd.recording import make_recording
from hds_pbd.systems import ProcessMonitor, SupportLocaliser

CATALOGUE = load_spindle_catalogue()
GEOMETRY = TaskGeometry()
LOADED_LEFT = np.array([-3.0, 0.5, 0.0, 0.0])  # N: the left support carries the contacts
NOISE_FREE = (0.0, 0.0, 0.0, 0.0)


def witness(fid: str) -> np.ndarray:
    return np.array(CATALOGUE.by_id(fid).witness, float)


def estimator(**kw) -> SupportOffsetEstimator:
    kw.setdefault("pose_std", NOISE_FREE)
    kw.setdefault("default_gap_m", 0.0)
    return SupportOffsetEstimator(CATALOGUE, GEOMETRY, **kw)


def run(est, pose, formation, forces=LOADED_LEFT, n=400, rng=None, pose_std=None):
    e = est.initial()
    for _ in range(n):
        q = np.array(pose, float)
        if rng is not None:
            q = q + rng.normal(0.0, pose_std)
        e = est.update(e, q, formation, forces, 0.005)
    return e


def test_witness_gaps_are_zero_and_jacobian_by_hand():
    # Head in the left rebate (a-4+d-5): a on the rebate's wall (gap grows with +x), d on
    # its upper side (gap grows with -y).
    z, h, r = estimator().measurement(witness("62"), "62", LOADED_LEFT)
    np.testing.assert_allclose(z, 0.0, atol=1e-5)  # the witness pose: within 0.01 mm
    np.testing.assert_allclose(h, [[1.0, 0.0], [0.0, -1.0]], atol=1e-9)
    np.testing.assert_allclose(r, np.eye(2) * 0.0002**2, rtol=1e-9)


def test_two_contacts_find_both_components():
    offset = np.array([0.0012, -0.0007])
    q = witness("62")
    q[:2] += offset  # the sensor sees the supports (and so the spindle in them) moved
    e = run(estimator(drift_std=0.0), q, "62")
    np.testing.assert_allclose(e.offset, offset, atol=2e-5)
    assert e.used == 400
    # Information adds up: prior 1/σ0², each sample 1 / (20 × 0.2 mm)² per component.
    expected = (1.0 / PRIOR_STD_M**2 + 400 / (20 * 0.0002**2)) ** -0.5
    np.testing.assert_allclose(e.std, expected, rtol=1e-6)
    np.testing.assert_allclose(
        SupportOffsetEstimator.corrected(q, e)[:2], witness("62")[:2], atol=2e-5
    )


def test_one_wall_contact_says_nothing_about_y():
    offset = np.array([-0.0015, 0.0010])
    q = witness("20")  # a-4 alone: the wall's normal is x
    q[:2] += offset
    e = run(estimator(drift_std=0.0), q, "20")
    assert e.offset[0] == pytest.approx(offset[0], abs=2e-5)
    assert e.offset[1] == pytest.approx(0.0, abs=1e-6)
    assert e.std[1] == pytest.approx(PRIOR_STD_M, rel=1e-6)


def test_noisy_pose_converges_within_a_tenth_of_a_millimetre():
    rng = np.random.default_rng(3)
    std = np.array([0.0005, 0.0005, 0.008727, 0.0002])
    offset = np.array([0.0018, 0.0009])
    q = witness("62")
    q[:2] += offset
    est = estimator(pose_std=std)
    e = run(est, q, "62", n=2000, rng=rng, pose_std=std)
    assert np.all(np.abs(e.offset - offset) < 0.1e-3)
    assert np.all(np.abs(e.offset - offset) < 3.0 * e.std)


def test_unloaded_support_and_no_contact_give_no_measurement():
    est = estimator()
    q = witness("62")
    q[:2] += (0.001, 0.001)
    assert est.measurement(q, "62", np.zeros(4)) is None  # the monitor lags the opening
    assert est.measurement(q, "2", LOADED_LEFT) is None  # no contact
    assert est.measurement(q, "no such formation", LOADED_LEFT) is None
    assert est.measurement(np.full(4, np.nan), "62", LOADED_LEFT) is None
    e = est.update(est.initial(), q, "62", np.zeros(4), 0.5)
    np.testing.assert_array_equal(e.offset, 0.0)
    assert e.used == 0
    # The random walk grows the variance by drift² per second.
    assert e.covariance[0, 0] == pytest.approx(PRIOR_STD_M**2 + 0.0002**2 * 0.5)


def test_a_misread_formation_is_gated_out():
    est = estimator(pose_std=(0.0005, 0.0005, 0.008727, 0.0002))
    q = witness("62")
    q[0] += 0.012  # a-4 reported, the head 12 mm off the wall
    e = est.update(est.initial(), q, "62", LOADED_LEFT, 0.005)
    np.testing.assert_array_equal(e.offset, 0.0)
    assert e.used == 0


def test_offset_is_bounded():
    est = estimator(max_offset_m=0.001, pose_std=(0.005, 0.005, 0.0, 0.0))
    q = witness("62")
    q[:2] += (0.003, -0.003)
    e = run(est, q, "62")
    np.testing.assert_allclose(e.offset, [0.001, -0.001])


def test_expected_gap_is_taken_off():
    q = witness("20")
    q[0] -= 0.0005  # the head's corner sunk 0.5 mm into the wall, as demonstrated
    est = estimator(expected_gaps={("20", "a-4"): -0.0005})
    z, _, _ = est.measurement(q, "20", LOADED_LEFT)
    assert z[0] == pytest.approx(0.0, abs=1e-9)
    assert estimator().measurement(q, "20", LOADED_LEFT)[0][0] == pytest.approx(-0.0005)


def test_vector_round_trip_and_bad_parameters():
    e = OffsetEstimate(np.array([1e-3, -2e-3]), np.array([[4e-6, 1e-7], [1e-7, 9e-6]]), 7)
    back = OffsetEstimate.from_vector(e.to_vector())
    np.testing.assert_array_equal(back.offset, e.offset)
    np.testing.assert_array_equal(back.covariance, e.covariance)
    assert back.used == 7
    np.testing.assert_allclose(back.std, [2e-3, 3e-3])
    with pytest.raises(ValueError, match="pose_std"):
        SupportOffsetEstimator(pose_std=(1.0, 2.0))
    with pytest.raises(ValueError, match="prior_std"):
        SupportOffsetEstimator(prior_std=0.0)
    with pytest.raises(ValueError, match="correlated_samples"):
        SupportOffsetEstimator(correlated_samples=0.5)
    with pytest.raises(ValueError, match="loaded_n"):
        SupportOffsetEstimator(loaded_n=math.nan)


def test_demonstrated_gaps_by_hand():
    q = witness("20")
    q[0] -= 0.0004
    n = 60
    poses = np.tile(q, (n, 1))
    forces = np.tile(LOADED_LEFT, (n, 1))
    forces[:10] = 0.0  # unloaded samples do not count
    rec = make_recording(np.arange(n) * 0.005, poses, forces)
    gaps = demonstrated_gaps([rec], [["20"] * n], CATALOGUE, GEOMETRY, min_samples=50)
    assert gaps == {("20", "a-4"): pytest.approx(-0.0004)}
    assert demonstrated_gaps([rec], [["20"] * n], CATALOGUE, GEOMETRY, min_samples=51) == {}
    with pytest.raises(ValueError, match="labels"):
        demonstrated_gaps([rec], [["20"] * (n - 1)], CATALOGUE, GEOMETRY)


# ------------------------------------------------------------------------- the LeafSystem


def localiser_diagram(pose, formation, forces=LOADED_LEFT):
    builder = DiagramBuilder()
    loc = builder.AddSystem(SupportLocaliser(estimator(), period_s=0.005))
    src = builder.AddSystem(ConstantVectorSource(np.asarray(pose, float)))
    left = builder.AddSystem(ConstantVectorSource(np.asarray(forces[:2], float)))
    right = builder.AddSystem(ConstantVectorSource(np.asarray(forces[2:], float)))
    form = builder.AddSystem(ConstantValueSource(AbstractValue.Make(formation)))
    builder.Connect(src.get_output_port(), loc.GetInputPort("spindle_pose"))
    builder.Connect(left.get_output_port(), loc.GetInputPort("left_force"))
    builder.Connect(right.get_output_port(), loc.GetInputPort("right_force"))
    builder.Connect(form.get_output_port(), loc.GetInputPort("formation"))
    return builder.Build(), loc


def test_leafsystem_ports():
    loc = SupportLocaliser(estimator())
    assert [loc.get_input_port(i).get_name() for i in range(loc.num_input_ports())] == [
        "spindle_pose",
        "left_force",
        "right_force",
        "formation",
    ]
    assert loc.GetInputPort("spindle_pose").size() == 4
    assert loc.GetOutputPort("corrected_pose").size() == 4
    assert loc.GetOutputPort("offset").size() == 3
    assert loc.num_discrete_state_groups() == 1
    with pytest.raises(ValueError, match="period_s"):
        SupportLocaliser(period_s=0.0)


def test_leafsystem_state_updates_and_corrected_pose():
    offset = np.array([0.0010, -0.0005])
    q = witness("62")
    q[:2] += offset
    diagram, loc = localiser_diagram(q, "62")
    sim = Simulator(diagram)
    ctx = loc.GetMyContextFromRoot(sim.get_context())
    np.testing.assert_array_equal(loc.GetOutputPort("corrected_pose").Eval(ctx), q)  # prior
    sim.AdvanceTo(1.0)
    e = loc.estimate(ctx)
    assert e.used == 200  # one sample per 5 ms, the first at t = 0
    np.testing.assert_allclose(e.offset, offset, atol=3e-5)
    out = loc.GetOutputPort("offset").Eval(ctx)
    np.testing.assert_allclose(out[:2], e.offset)
    assert out[2] == pytest.approx(e.std.max())
    np.testing.assert_allclose(loc.GetOutputPort("corrected_pose").Eval(ctx), q - [*e.offset, 0, 0])


def test_leafsystem_holds_without_contact():
    diagram, loc = localiser_diagram(witness("62"), "2")
    sim = Simulator(diagram)
    sim.AdvanceTo(0.5)
    e = loc.estimate(loc.GetMyContextFromRoot(sim.get_context()))
    np.testing.assert_array_equal(e.offset, 0.0)
    assert e.used == 0


def test_monitor_reading_the_corrected_pose_makes_no_algebraic_loop():
    # Monitor -> localiser (formation) -> monitor (corrected pose): the loop is broken by
    # the localiser's discrete state, so the Diagram builds and simulates.
    builder = DiagramBuilder()
    loc = builder.AddSystem(SupportLocaliser(estimator(), period_s=0.005))
    mon = builder.AddSystem(ProcessMonitor(period_s=0.005))
    q = witness("62")
    src = builder.AddSystem(ConstantVectorSource(q))
    left = builder.AddSystem(ConstantVectorSource(LOADED_LEFT[:2]))
    right = builder.AddSystem(ConstantVectorSource(LOADED_LEFT[2:]))
    builder.Connect(src.get_output_port(), loc.GetInputPort("spindle_pose"))
    for system in (loc, mon):
        builder.Connect(left.get_output_port(), system.GetInputPort("left_force"))
        builder.Connect(right.get_output_port(), system.GetInputPort("right_force"))
    builder.Connect(loc.GetOutputPort("corrected_pose"), mon.GetInputPort("spindle_pose"))
    builder.Connect(mon.GetOutputPort("formation"), loc.GetInputPort("formation"))
    sim = Simulator(builder.Build())
    sim.AdvanceTo(0.2)
    ctx = mon.GetMyContextFromRoot(sim.get_context())
    assert mon.GetOutputPort("formation").Eval(ctx) != ""
