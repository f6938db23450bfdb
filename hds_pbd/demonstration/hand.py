"""The simulated person's hand: a LeafSystem that plays a plan on a task's free part."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from hds_pbd.demonstration.plans import Guarded, Hold, Move, Segment, Style, _arc

if TYPE_CHECKING:
    from pydrake.systems.framework import LeafSystem


SPINDLE_LOAD_CELLS = ("left", "right")
"""The spindle's load cells: the hand's default force inputs."""


def make_hand_system(
    plan: Sequence[Segment],
    style: Style,
    start: np.ndarray,
    period: float,
    load_cells: Sequence[str] = SPINDLE_LOAD_CELLS,
) -> LeafSystem:
    """The :class:`HumanHand` LeafSystem (built lazily: importing this module needs no Drake).

    Parameters
    ----------
    plan
        The segments to play (with the style applied).
    style
        The person's style.
    start : numpy.ndarray, shape (>= 3,)
        The desired pose at t = 0 (x m, y m, θ rad, ...).
    period
        The update period, s.
    load_cells
        The task's load cells, in order: one force input ``<cell>_force`` each (the
        spindle's ``left_force``, ``right_force``). A push stops on the one it names, or on
        any (``"any"``).
    """
    from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

    class HumanHand(LeafSystem):
        """Plays a plan as the hand's desired state (x, y, θ, ẋ, ẏ, θ̇).

        .. pydrake_system::

            name: HumanHand
            input_ports:
            - spindle_pose
            - <cell>_force (one per load cell; the spindle's left_force, right_force)
            output_ports:
            - desired_state
            - segment

        Input ports
        -----------
        spindle_pose : vector (4,)
            Sensed (x m, y m, θ rad, δ m).
        <cell>_force : vector (2,)
            Sensed force of each load cell (the spindle's ``left_force``,
            ``right_force``), N.

        Output ports
        ------------
        desired_state : vector (6,)
            For the plant's ``hand`` desired-state input.
        segment : vector (1,)
            Index of the segment being played (``len(plan)`` when done).

        The discrete state (k, t0, x0, y0, θ0) is the segment index, its start time (s) and
        the desired pose at its start; a periodic update every ``period`` s ends a segment
        when its time is up or its guard fires (so does a forced unrestricted update).
        """

        def __init__(self) -> None:
            super().__init__()
            self._plan = list(plan)
            self._style = style
            self._pose = self.DeclareVectorInputPort("spindle_pose", 4)
            self._cells = {
                name: self.DeclareVectorInputPort(f"{name}_force", 2) for name in load_cells
            }
            x0 = np.array([0.0, 0.0, *np.asarray(start, dtype=float)[:3]])
            self._state = self.DeclareDiscreteState(x0)
            self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
            self.DeclareForcedUnrestrictedUpdateEvent(self._update)
            self.DeclareVectorOutputPort("desired_state", 6, self._calc_desired)
            self.DeclareVectorOutputPort(
                "segment", 1, lambda c, o: o.SetAtIndex(0, c.get_discrete_state(0).value()[0])
            )

        # The pose and velocity of segment k at time t, from its start state.
        def _eval(self, k: int, t: float, t0: float, p0: np.ndarray):
            sp = self._style.speed
            if k >= len(self._plan):
                return p0.copy(), np.zeros(3), False
            seg = self._plan[k]
            tau = t - t0
            if isinstance(seg, Hold):
                return p0.copy(), np.zeros(3), tau >= seg.duration / sp
            if isinstance(seg, Move):
                target = np.asarray(seg.target, dtype=float)
                if seg.relative:
                    target = p0 + target
                T = seg.duration / sp
                s = min(max(tau / T, 0.0), 1.0)
                b = 0.5 - 0.5 * math.cos(math.pi * s)
                db = 0.5 * math.pi * math.sin(math.pi * s) / T if s < 1.0 else 0.0
                if seg.pivot is None:
                    pose = p0 + b * (target - p0)
                    vel = db * (target - p0)
                else:
                    pose, vel = _arc(p0, target, np.asarray(seg.pivot, dtype=float), b, db)
                if seg.wiggle:
                    amp = np.asarray(self._style.wiggle) * math.sin(math.pi * s)
                    w = 2 * math.pi * np.asarray(self._style.wiggle_hz)
                    pose = pose + amp * np.sin(w * tau)
                    vel = vel + amp * w * np.cos(w * tau)
                return pose, vel, tau >= T
            v = np.asarray(seg.velocity, dtype=float) * sp
            if seg.pivot is not None:
                c = np.asarray(seg.pivot, dtype=float)
                ang = v[2] * tau
                ca, sa = math.cos(ang), math.sin(ang)
                rel = p0[:2] - c
                rel = np.array([ca * rel[0] - sa * rel[1], sa * rel[0] + ca * rel[1]])
                pose = np.array([*(c + rel), p0[2] + ang])
                vel = np.array([-v[2] * rel[1], v[2] * rel[0], v[2]])
                return pose, vel, tau >= seg.timeout / sp
            return p0 + v * tau, v, tau >= seg.timeout / sp

        def _calc_desired(self, context, output: BasicVector) -> None:
            k, t0, *p0 = context.get_discrete_state(0).value()
            pose, vel, _ = self._eval(int(k), context.get_time(), t0, np.array(p0))
            output.SetFromVector(np.concatenate([pose, vel]))

        def _guard(self, context, seg: Guarded) -> bool:
            if seg.force > 0.0:
                if seg.side == "any":
                    felt = max(float(np.linalg.norm(p.Eval(context))) for p in self._cells.values())
                else:
                    felt = float(np.linalg.norm(self._cells[seg.side].Eval(context)))
                if felt > seg.force:
                    return True
            if seg.delta > 0.0 and float(self._pose.Eval(context)[3]) > seg.delta:
                return True
            return False

        def _update(self, context, state) -> EventStatus:
            k, t0, *p0 = context.get_discrete_state(0).value()
            k = int(k)
            t = context.get_time()
            if k >= len(self._plan):
                return EventStatus.DidNothing()
            pose, _, done = self._eval(k, t, t0, np.array(p0))
            seg = self._plan[k]
            if isinstance(seg, Guarded) and not done:
                done = self._guard(context, seg)
            if done:
                state.get_mutable_discrete_state(0).SetFromVector(
                    np.array([k + 1, t, *pose], dtype=float)
                )
                return EventStatus.Succeeded()
            return EventStatus.DidNothing()

    return HumanHand()
