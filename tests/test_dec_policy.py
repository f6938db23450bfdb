"""The Discrete Event Controller's policy: a pure step over a frozen state, without Drake."""

import dataclasses as dc
import math
import subprocess
import sys

import numpy as np
import pytest

from hds_pbd.contact.formations import load_spindle_catalogue
from hds_pbd.control.command import TaskCommand
from hds_pbd.control.dec_policy import HOLD, RELEASE, DecParams, DecPolicy, DecState
from hds_pbd.control.synthesis import EventCommand, FollowState

CAT = load_spindle_catalogue()
A, B, C = "a", "b", "c"  # formations of a made-up task: only stored commands are used

LINE = np.column_stack([np.linspace(0.0, 0.02, 21), np.zeros(21), np.zeros(21)])
"""A demonstrated trajectory: 20 mm along +x, a point every mm."""


def _along_x(source, target, force=(0.0, 0.0, 0.0)):
    """A demonstrated event along ``LINE`` at 10 mm/s, y force-controlled at ``force``."""
    return EventCommand(
        source,
        target,
        TaskCommand(selection=(1, 0, 1), force=force),
        True,
        1,
        aim=(0.02, 0.0, 0.0),
        approach=(1.0, 0.0),
        speed=0.01,
        paths=(LINE,),
    )


def _policy(commands, **params):
    return DecPolicy(commands, CAT, DecParams(period_s=0.01, **params))


def _run(policy, samples, path, formation=A, held=None):
    """The states after each ``(t, x)`` sample: the robot at x (m) on the line."""
    held = held or DecState()
    out = []
    for t, x in samples:
        held = policy.step(held, t, formation, path, np.array([x, 0.0, 0.0, 0.0]))
        out.append(held)
    return out


def test_the_policy_imports_no_drake():
    code = "import sys, hds_pbd.control.dec_policy; print('pydrake' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "False"


@pytest.mark.parametrize(
    ("name", "value", "rule"),
    [
        ("period_s", 0.0, "> 0"),
        ("assume_after_s", -1.0, "> 0"),
        ("reach_m", 0.0, "> 0"),
        ("stall_after_s", math.nan, "> 0"),
        ("stall_push", 0.9, "finite and >= 1"),
        ("max_push", math.inf, "finite and >= 1"),
        ("undemonstrated", "nearest", "'local' or 'witness'"),
        ("retrace_speed", 0.0, "> 0"),
        ("trail_step_m", -0.001, "> 0"),
        ("trail_filter_s", -0.1, ">= 0"),
        ("home_hold_s", -0.1, ">= 0"),
        ("compression_gain", -1.0, "finite and >= 0"),
        ("compression_gain", math.inf, "finite and >= 0"),
        ("compression_direction", (1.0, 1.0), "a unit vector (x, y)"),
        ("compression_direction", "x", "a unit vector (x, y)"),
        ("goal_press", -0.5, "finite and >= 0"),
        ("goal_press", math.nan, "finite and >= 0"),
    ],
)
def test_parameters_are_checked_once_naming_the_parameter_and_value(name, value, rule):
    kwargs = {"period_s": 0.01, name: value}
    with pytest.raises(ValueError) as e:
        DecParams(**kwargs)
    assert str(e.value) == f"DiscreteEventController {name} must be {rule}, got {value!r}"


def test_parameters_are_floats_and_give_the_filter_gain():
    params = DecParams(period_s=1, stall_push=2, trail_filter_s=4)
    assert (params.period_s, params.stall_push) == (1.0, 2.0)
    assert type(params.stall_push) is float and params.alpha == 0.25
    assert DecParams(period_s=0.01, trail_filter_s=0.0).alpha == 1.0
    assert DecParams(period_s=0.1, trail_filter_s=0.05).alpha == 1.0  # at most 1
    assert DecParams(period_s=0.01, undemonstrated="local").local
    with pytest.raises(dc.FrozenInstanceError):
        params.period_s = 2.0


def test_goal_no_plan_and_a_plan_not_yet_from_here():
    policy = _policy({(A, B): _along_x(A, B)})
    held = DecState(stalls=3, home=A)
    at_goal = policy.step(held, 0.0, B, (B,), None)
    assert at_goal.command is RELEASE and at_goal.stalls == 3 and at_goal.event == ()
    no_plan = policy.step(held, 0.0, B, (), None)
    assert no_plan.command is HOLD and no_plan.stalls == 3
    # The plan starts where the robot was (the planner is a period behind): held as it is.
    assert policy.step(held, 0.0, B, (A, B), None) is held


def test_without_a_pose_the_stored_command_is_issued_unsteered():
    ab = _along_x(A, B, force=(0.0, 2.0, 0.0))
    state = _policy({(A, B): ab}).step(DecState(), 0.0, A, (A, B, C), None)
    assert state.command is ab.command and state.event == state.acting == (A, B)
    assert state.home == A and state.home_since == 0.0 and len(state.trail) == 0


def test_a_stall_pushes_harder_once_per_stall_up_to_the_limit():
    policy = _policy({(A, B): _along_x(A, B, force=(0.0, 2.0, 0.0))}, stall_after_s=2.0)
    # Stuck 5 mm along: no headway after the first update; a stall every 2 s.
    times = [0.0, 1.9, 2.0, 2.1, 4.0, 4.1, 6.0, 6.1, 8.0, 8.1]
    states = _run(policy, [(t, 0.005) for t in times], (A, B))
    assert [s.stalls for s in states] == [0, 0, 1, 1, 2, 2, 3, 3, 4, 4]
    # 2 N as demonstrated until the update after a stall, then x 1.5 a stall, at most x 3.
    want = [2.0, 2.0, 2.0, 3.0, 3.0, 4.5, 4.5, 6.0, 6.0, 6.0]
    assert [s.command.force[1] for s in states] == pytest.approx(want)
    assert states[2].push == (A, (A, B), 1.5) and states[-1].push == (A, (A, B), 3.0)
    assert states[2].stalled_in == A
    # Velocity-controlled x is steered along +x, at the demonstrated 10 mm/s.
    assert states[0].command.velocity[0] == pytest.approx(0.01)


def test_push_one_never_pushes_harder():
    policy = _policy({(A, B): _along_x(A, B, force=(0.0, 2.0, 0.0))}, stall_push=1.0)
    states = _run(policy, [(t, 0.005) for t in (0.0, 2.0, 2.1)], (A, B))
    assert states[-1].stalls == 1 and states[-1].command.force[1] == 2.0


def test_headway_resets_the_stall_timer():
    policy = _policy({(A, B): _along_x(A, B)}, stall_after_s=2.0)
    # 5 mm on at 1.5 s: the clock starts again then, and the stall comes 2 s later.
    samples = [(0.0, 0.005), (1.5, 0.010), (3.4, 0.010), (3.5, 0.010)]
    states = _run(policy, samples, (A, B))
    assert [s.headway_at for s in states] == [0.0, 1.5, 1.5, 3.5]
    assert [s.stalls for s in states] == [0, 0, 0, 1]
    assert states[1].headway[0] == 10  # the nearest point of the path: 10 mm along
    # One point further (1 mm) is no headway: less than HEADWAY_POINTS.
    creep = _run(policy, [(0.0, 0.005), (1.5, 0.006), (2.0, 0.006)], (A, B))
    assert [s.headway_at for s in creep] == [0.0, 0.0, 2.0] and creep[-1].stalls == 1


def test_a_done_motion_is_taken_as_made_after_the_limit_never_the_goal():
    commands = {(A, B): _along_x(A, B), (B, C): _along_x(B, C, force=(0.0, 1.0, 0.0))}
    policy = _policy(commands, assume_after_s=1.0)
    # 27 mm: 1 mm from the pursued end (the path's end pushed 8 mm on), inside slow_m.
    states = _run(policy, [(0.0, 0.027), (0.5, 0.027), (1.0, 0.027)], (A, B, C))
    assert states[0].arrived_at == 0.0 and states[0].follow.final
    assert states[1].event == (A, B) and states[1].step == 0
    # Done and waited 1 s with no event seen: on with the plan's next event.
    assert states[2].event == states[2].acting == (B, C) and states[2].step == 1
    assert states[2].command is commands[(B, C)].command
    assert states[2].follow == FollowState() and math.isnan(states[2].arrived_at)
    # The last event before the goal is never taken as made.
    last = _run(policy, [(0.0, 0.027), (5.0, 0.027)], (A, B))
    assert last[-1].event == (A, B) and last[-1].step == 0


def test_the_way_back_home_retraces_the_trail():
    policy = _policy({(A, B): _along_x(A, B)}, trail_filter_s=0.0, home_hold_s=0.0)
    (at_home,) = _run(policy, [(0.0, 0.0)], (A, B))
    assert at_home.home == A and at_home.trail.tolist() == [[0.0, 0.0, 0.0]]
    # In B, 5 mm on (more than trail_step_m): the trail gains the pose; the plan goes home.
    back = policy.step(at_home, 0.1, B, (B, A), np.array([0.005, 0.0, 0.0, 0.0]))
    assert back.trail.tolist() == [[0.0, 0.0, 0.0], [0.005, 0.0, 0.0]]
    assert back.event == back.acting == (B, A) and back.retrace is not None
    assert back.retrace.paths[0].tolist() == [[0.005, 0.0, 0.0], [0.0, 0.0, 0.0]]
    assert back.retrace.aim == (0.0, 0.0, 0.0) and back.retrace.approach == (-1.0, 0.0)
    # Pursuing the trail's start, 5 mm back (beyond the 4 mm lookahead), at retrace_speed.
    assert back.command.velocity == pytest.approx((-0.01, 0.0, 0.0))
    # On the way back the trail is not extended, and the same retrace is carried on.
    on = policy.step(back, 0.2, B, (B, A), np.array([0.002, 0.0, 0.0, 0.0]))
    assert on.trail is back.trail and on.retrace is back.retrace


def test_the_pose_filter_smooths_the_trail_pose():
    policy = _policy({}, trail_filter_s=0.04)  # alpha = 0.01 / 0.04 = 0.25
    first = policy.step(DecState(), 0.0, A, (), np.array([0.0, 0.0, 0.0, 0.0]))
    second = policy.step(first, 0.01, A, (), np.array([0.004, 0.0, 0.0, 0.0]))
    assert second.smoothed.tolist() == [0.001, 0.0, 0.0]
    # A pose that is not finite leaves the filter where it was.
    third = policy.step(second, 0.02, A, (), np.array([math.nan, 0.0, 0.0, 0.0]))
    assert third.smoothed is second.smoothed


def _pushing_in(shown_delta: float, force_x: float = -5.0) -> EventCommand:
    """An event along ``LINE`` with world x force-controlled at ``force_x`` (N on the
    supports; negative: pushing a part whose cap points along +x at θ = 0 into it), the
    demonstrated compression ``shown_delta`` (m) at every point."""
    return dc.replace(
        _along_x(A, B),
        command=TaskCommand(selection=(0, 1, 1), force=(force_x, 0.0, 0.0)),
        compressions=(np.full(len(LINE), shown_delta),),
    )


def _force_at(policy: DecPolicy, delta: float, theta: float = 0.0) -> tuple:
    pose = np.array([0.005, 0.0, theta, delta])
    return policy.step(DecState(), 0.0, A, (A, B, C), pose).command.force


def test_a_cap_compressed_less_than_shown_is_pushed_harder_by_the_gain():
    policy = _policy({(A, B): _pushing_in(0.030)}, compression_gain=600.0)
    # 4 mm short: 600 N/m x 0.004 m = 2.4 N more along the push (-x), by hand.
    assert _force_at(policy, 0.026) == pytest.approx((-7.4, 0.0, 0.0), abs=1e-9)
    # As compressed as shown, or more: the demonstrated force.
    assert _force_at(policy, 0.030) == pytest.approx((-5.0, 0.0, 0.0))
    assert _force_at(policy, 0.034) == pytest.approx((-5.0, 0.0, 0.0))


def test_the_extra_push_is_bounded_by_max_push_and_off_at_gain_zero():
    policy = _policy({(A, B): _pushing_in(0.030)}, compression_gain=600.0, max_push=1.2)
    assert _force_at(policy, 0.0) == pytest.approx((-6.0, 0.0, 0.0))  # 1.2 x 5 N
    off = _policy({(A, B): _pushing_in(0.030)})
    assert _force_at(off, 0.0) == pytest.approx((-5.0, 0.0, 0.0))


def test_no_extra_push_where_the_demonstration_did_not_push_the_cap_in():
    # Pulling away (+x on the supports) is not a push into the cap.
    policy = _policy({(A, B): _pushing_in(0.030, force_x=5.0)}, compression_gain=600.0)
    assert _force_at(policy, 0.0) == pytest.approx((5.0, 0.0, 0.0))
    # No compressions known (e.g. a retraced trail or a geometric command): as stored.
    bare = _policy({(A, B): dc.replace(_pushing_in(0.03), compressions=())}, compression_gain=600.0)
    assert _force_at(bare, 0.0) == pytest.approx((-5.0, 0.0, 0.0))


def test_the_extra_push_follows_the_part_axis_onto_the_force_controlled_axes():
    # Part turned 90 deg: the cap's push is along -y, and only x is force-controlled here,
    # so nothing of it can be added; with both force-controlled, it all goes on y.
    policy = _policy({(A, B): _pushing_in(0.030)}, compression_gain=600.0)
    assert _force_at(policy, 0.026, theta=math.pi / 2) == pytest.approx((-5.0, 0.0, 0.0))
    both = dc.replace(
        _pushing_in(0.030, force_x=-3.0),
        command=TaskCommand(selection=(0, 0, 1), force=(-3.0, -4.0, 0.0)),
    )
    policy = _policy({(A, B): both}, compression_gain=600.0)
    # The push -(cos, sin)(90 deg) = (0, -1): shown 4 N along it, 2.4 N added on y.
    assert _force_at(policy, 0.026, theta=math.pi / 2) == pytest.approx((-3.0, -6.4, 0.0))


def test_a_goal_held_from_two_directions_is_not_pushed_into_compliantly():
    # Compliance across the goal's normal needs a goal whose contacts push one way (an
    # insertion); into a corner (normals spanning the plane) the events are steered.
    from hds_pbd.control.synthesis import press_command

    def rank(fid):
        selection = press_command(CAT, fid, 1.0).selection[:2]
        return 2 - sum(selection)

    touching = [f.id for f in CAT.formations if f.primitives]
    corner = next(f for f in touching if rank(f) == 2)
    line = next(f for f in touching if rank(f) == 1 and f != corner)
    start = next(f for f in touching if f not in (corner, line))
    policy = _policy({}, goal_press=4.0)
    pose = np.array(CAT.by_id(start).witness)
    into_line = policy.step(DecState(), 0.0, start, (start, line), pose)
    assert into_line.compliant and into_line.command.selection == (1, 0, 0)
    into_corner = policy.step(DecState(), 0.0, start, (start, corner), pose)
    assert into_corner.compliant  # it has touched: remembered, for a later insertion
    assert into_corner.command.selection != (1, 0, 0)
