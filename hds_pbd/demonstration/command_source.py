"""The teleoperation command source: the LeafSystem that polls an input device and
integrates its commands into the hand's set-point, and the set-point's marker in Meshcat."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Box, Rgba
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import (
    BasicVector,
    Context,
    EventStatus,
    LeafSystem,
    State,
)

from hds_pbd.demonstration.devices import InputDevice, TeleopLimits, _limit_norm

DEFAULT_POLL_PERIOD = 0.02
"""Input polling period, s (50 Hz)."""


# Discrete state layout of TeleopCommandSource.
_T, _POSE, _RATE, _QUEUE, _FINISHED = 0, slice(1, 4), slice(4, 7), slice(7, 10), 10


class TeleopCommandSource(LeafSystem):
    """The hand's set-point, moved by an input device.

    .. pydrake_system::

        name: TeleopCommandSource
        input_ports:
        - spindle_pose
        output_ports:
        - desired_state
        - finished

    Input ports
    -----------
    spindle_pose : vector (4,)
        Sensed (x m, y m, θ rad, δ m): the set-point is kept within ``limits.lead`` of it.

    Output ports
    ------------
    desired_state : vector (6,)
        (x, y, θ, ẋ, ẏ, θ̇) for the plant's ``hand`` desired-state input: the set-point
        moves at a constant rate between polls.
    finished : vector (1,)
        1 once the device asked to finish.

    State
    -----
    Discrete (11,): the poll time t_k (s), the set-point at t_k (x, y, θ), its rate until
    the next poll (ẋ, ẏ, θ̇), the queue of steps not yet paid out (x, y, θ), finished.
    Abstract: the device's previous reading. An initialization event takes the device's
    baseline and polls at t = 0; a periodic unrestricted update polls every ``period``, and
    a forced unrestricted update (``CalcForcedUnrestrictedUpdate``) polls once.

    Parameters
    ----------
    device
        An :class:`InputDevice`.
    initial_pose
        The set-point at t = 0 (x m, y m, θ rad[, δ]).
    limits
        :class:`TeleopLimits` (default: its defaults).
    period
        Polling period, s.
    """

    def __init__(
        self,
        device: InputDevice,
        initial_pose: Sequence[float],
        limits: TeleopLimits | None = None,
        period: float = DEFAULT_POLL_PERIOD,
    ) -> None:
        super().__init__()
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"period must be finite and > 0, got {period!r}")
        self._device = device
        self._limits = limits or TeleopLimits()
        self._limits.validate()
        self._period = float(period)
        x0 = np.zeros(11)
        x0[_POSE] = np.asarray(initial_pose, dtype=float)[:3]
        self._pose = self.DeclareVectorInputPort("spindle_pose", 4)
        self._state = self.DeclareDiscreteState(x0)
        self._reading = self.DeclareAbstractState(AbstractValue.Make(device.baseline()))
        self.DeclareInitializationUnrestrictedUpdateEvent(self._initialize)
        self.DeclarePeriodicUnrestrictedUpdateEvent(self._period, self._period, self._update)
        self.DeclareForcedUnrestrictedUpdateEvent(self._update)
        self.DeclareVectorOutputPort("desired_state", 6, self._calc_desired)
        self.DeclareVectorOutputPort(
            "finished",
            1,
            lambda c, o: o.SetAtIndex(0, c.get_discrete_state(self._state).value()[_FINISHED]),
        )

    @property
    def device(self) -> InputDevice:
        return self._device

    @property
    def limits(self) -> TeleopLimits:
        return self._limits

    def _calc_desired(self, context: Context, output: BasicVector) -> None:
        s = context.get_discrete_state(self._state).value()
        rate = s[_RATE]
        pose = s[_POSE] + rate * (context.get_time() - s[_T])
        output.SetFromVector(np.concatenate([pose, rate]))

    def _initialize(self, context: Context, state: State) -> EventStatus:
        return self._poll(context, state, self._device.baseline())

    def _update(self, context: Context, state: State) -> EventStatus:
        return self._poll(context, state, context.get_abstract_state(self._reading).get_value())

    def _poll(self, context: Context, state: State, previous: Any) -> EventStatus:
        lim = self._limits
        dt = self._period
        t = context.get_time()
        s = context.get_discrete_state(self._state).value().copy()
        pose = s[_POSE] + s[_RATE] * (t - s[_T])
        reading = self._device.read(t)
        cmd = self._device.command(reading, previous)
        finished = bool(s[_FINISHED]) or cmd.finish
        queue = s[_QUEUE] + np.asarray(cmd.step, dtype=float)
        queue[:2] = _limit_norm(queue[:2], lim.max_queue[0])
        queue[2] = float(np.clip(queue[2], -lim.max_queue[1], lim.max_queue[1]))
        v = np.asarray(cmd.velocity, dtype=float).copy()
        v[:2] = _limit_norm(v[:2], lim.max_speed)
        v[2] = float(np.clip(v[2], -lim.max_rate, lim.max_rate))
        # Pay out the queue with what the velocity leaves of the speed limits.
        take = np.zeros(3)
        take[:2] = _limit_norm(queue[:2], max(lim.max_speed - float(np.linalg.norm(v[:2])), 0) * dt)
        budget = max(lim.max_rate - abs(v[2]), 0.0) * dt
        take[2] = float(np.clip(queue[2], -budget, budget))
        queue -= take
        if finished:
            v[:] = 0.0
        end = pose + v * dt + take
        # The leash to the measured pose, then the workspace.
        measured = np.asarray(self._pose.Eval(context), dtype=float)[:3]
        pose[:2] = measured[:2] + _limit_norm(pose[:2] - measured[:2], lim.lead[0])
        end[:2] = measured[:2] + _limit_norm(end[:2] - measured[:2], lim.lead[0])
        pose[2] = measured[2] + float(np.clip(pose[2] - measured[2], -lim.lead[1], lim.lead[1]))
        end[2] = measured[2] + float(np.clip(end[2] - measured[2], -lim.lead[1], lim.lead[1]))
        low, high = np.array(lim.workspace[0::2]), np.array(lim.workspace[1::2])
        pose, end = np.clip(pose, low, high), np.clip(end, low, high)
        out = np.zeros(11)
        out[_T] = t
        out[_POSE] = pose
        out[_RATE] = (end - pose) / dt
        out[_QUEUE] = queue
        out[_FINISHED] = float(finished)
        state.get_mutable_discrete_state(self._state).SetFromVector(out)
        state.get_mutable_abstract_state(self._reading).set_value(reading)
        return EventStatus.Succeeded()


class SetpointMarker(LeafSystem):
    """Draws the hand's set-point in Meshcat: a thin bar along the part's x axis (the
    spindle's axis).

    .. pydrake_system::

        name: SetpointMarker
        input_ports:
        - desired_state

    Stateless: it publishes (periodically and at initialization), it updates nothing.

    Parameters
    ----------
    meshcat : pydrake.geometry.Meshcat
        Where to draw.
    height
        z of the task plane in world, m.
    length
        The bar's length, m (the part's extent along its x axis).
    period
        Publishing period, s.
    origin, yaw
        The task frame in world: origin (m) and yaw (rad) in the horizontal plane.
    """

    def __init__(
        self,
        meshcat: Any,
        height: float,
        length: float,
        period: float = 1 / 32,
        *,
        origin: Sequence[float] = (0.0, 0.0),
        yaw: float = 0.0,
    ) -> None:
        super().__init__()
        self._meshcat = meshcat
        self._height = float(height)
        self._X_WT = RigidTransform(
            RotationMatrix.MakeZRotation(float(yaw)), [float(origin[0]), float(origin[1]), 0.0]
        )
        self._desired = self.DeclareVectorInputPort("desired_state", 6)
        meshcat.SetObject("teleop/setpoint", Box(length, 0.003, 0.003), Rgba(1.0, 0.5, 0.0, 0.6))
        self.DeclarePeriodicPublishEvent(period, 0.0, self._publish)
        self.DeclareInitializationPublishEvent(self._publish)

    def _publish(self, context: Context) -> EventStatus:
        x, y, th = self._desired.Eval(context)[:3]
        X_TS = RigidTransform(RotationMatrix.MakeZRotation(th), [x, y, self._height])
        self._meshcat.SetTransform("teleop/setpoint", self._X_WT @ X_TS, context.get_time())
        return EventStatus.Succeeded()
