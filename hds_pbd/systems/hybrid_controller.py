"""The hybrid force-velocity controller (the HDS loop's Continuous Controller) as a LeafSystem.

The control law is :mod:`hds_pbd.control.hybrid`; this system supplies it with the task
Jacobian, the task velocity, the spindle's attitude and the gravity torques, computed on its
own contact-free model of the arm (:func:`~hds_pbd.control.controller_plant.
MakeScorbotControllerPlant`), and holds the result like a digital controller: one update per
period computes the torques, which the output holds until the next one.

The periodic update is an unrestricted update (it writes only the discrete state): in a
diagram with the plant's sampled output ports, the plant's own step is one too, so the
controller runs in the same pass as the step and the other HDS blocks and reads the sensors
they read, at the start of the period (the torques then act from the next step). As a
discrete update it would run after the step and have the sensors computed a second time
every period.

It also holds the arm state it sampled (``desired_state``). Wired to the plant's desired-state
input with the actuators' PD gains ``kp = 0``, ``kd = intersample_damping()``
(:func:`~hds_pbd.station.hybrid_control.MakeHybridControlDiagram` does this when the controller's
period is longer than the plant's step), the plant applies the held torques plus
``−K_d (q̇ − q̇_k)``, SAP's implicit damping of the velocity change since the sample: the law's
torque at each sample, and between samples a damping the discrete solver treats implicitly,
so that the law's stiff damping terms stay stable at a period of a few steps.
"""

from __future__ import annotations

import math
from bisect import bisect_right

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import (
    BasicVector,
    Context,
    DiscreteValues,
    EventStatus,
    LeafSystem,
    State,
)

from hds_pbd.control.command import TaskCommand
from hds_pbd.control.controller_plant import MakeScorbotControllerPlant, effort_limits
from hds_pbd.control.hybrid import TASK_TWIST, HybridGains, HybridLaw
from hds_pbd.plant.dimensions import DIMENSIONS, TaskDimensions
from hds_pbd.plant.kinematics import solve_spindle_ik
from hds_pbd.plant.part_plant import TaskPlantModel
from hds_pbd.plant.scorbot_task import solve_part_ik, task_dimensions
from hds_pbd.systems.periods import CONTROLLER_PERIOD_S
from hds_pbd.systems.timing import timed_update

__all__ = ["HybridForceVelocityController", "TaskCommandSchedule"]


class HybridForceVelocityController(LeafSystem):
    """τ = sat(Jᵀ [S·F_v + (I − S)·F_f ; z and tilt hold] + g(q) − D_q q̇).

    .. pydrake_system::

        name: HybridForceVelocityController
        input_ports:
        - scorbot_state
        - left_force
        - right_force
        - command
        output_ports:
        - joint_torques
        - integrals
        - task_velocity
        - desired_state

    Ports
    -----
    scorbot_state (input, vector (10,))
        The arm's (q rad, q̇ rad/s), base to roll.
    left_force, right_force (input, vector (2,) each)
        Force of the spindle on each support, world (x, y), N. The measured task force F is
        their sum (the contact force on the spindle is −F). For a ``task``: one port
        ``<fixture>_force`` per load cell of ``task.load_cells`` instead.
    command (input, abstract :class:`~hds_pbd.control.command.TaskCommand`)
        u(t): selection and set-points.
    joint_torques (output, vector (5,))
        N·m, held from the last update (discrete state), within the effort limits.
    integrals (output, vector (6,))
        The integrators (discrete state, below).
    task_velocity (output, vector (3,))
        (v_x m/s, v_y m/s, ω_z rad/s) of the spindle frame, world, from J q̇ (for logging).
    desired_state (output, vector (10,))
        The arm state (q rad, q̇ rad/s) the last update sampled, held: the desired state of
        the plant's actuator PD when the inter-sample damping is on (module docstring).

    Discrete state: group 0, τ (5, N·m); group 1, ∫(v_d − v) dt (3, task frame: m, m, rad)
    then ∫(F_d − F) dt (3, task frame: N·s, N·s, N·m·s); group 2, the sampled arm state (10).
    The state outputs are the state itself (no Python call per step). Updated at
    initialization, every ``period``, and on a forced discrete update
    (``CalcForcedDiscreteUpdate``).

    Parameters
    ----------
    gains : HybridGains, optional
        Default :class:`~hds_pbd.control.hybrid.HybridGains` (its docstring gives units).
    period : float
        Update period, s (default :data:`~hds_pbd.systems.periods.CONTROLLER_PERIOD_S`, the
        plant's 1 ms step).
    z_ref : float, optional
        Height of the spindle axis to hold, m; default the task plane.
    dims : TaskDimensions
        The arm and spindle the controller models.
    task : TaskPlantModel, optional
        Another task's part as the payload, held at its grasp; its load cells' ports;
        the task plane's height and the robot base from it. Default: the spindle.

    Attributes
    ----------
    compute_time_s
        Wall time spent in this system's updates since construction, s (diagnostics, not
        state: it does not roll back with a context).
    """

    def __init__(
        self,
        gains: HybridGains | None = None,
        *,
        period: float = CONTROLLER_PERIOD_S,
        z_ref: float | None = None,
        dims: TaskDimensions = DIMENSIONS,
        task: TaskPlantModel | None = None,
    ) -> None:
        super().__init__()
        self.compute_time_s = 0.0
        if not period > 0:
            raise ValueError(f"period must be > 0, got {period!r}")
        self._gains = gains if gains is not None else HybridGains()
        self._period = float(period)
        if task is not None:
            if float(task.yaw) != 0.0:
                # The law works in world axes; the load cells read in the task frame's.
                raise ValueError(
                    f"HybridForceVelocityController: task {task.name!r} has workspace.yaw = "
                    f"{task.yaw!r}: the controller needs a task frame with the world's axes "
                    "(workspace.yaw = 0)"
                )
            dims = task_dimensions(task, dims)
        self._z_ref = float(dims.layout.spindle_height if z_ref is None else z_ref)
        # The controller's model of the arm. Its context is a scratch pad: every update
        # overwrites q and q̇ before reading anything, so no simulation state lives here.
        self._plant = MakeScorbotControllerPlant(dims, task)
        self._plant_context = self._plant.CreateDefaultContext()
        self._frame_S = self._plant.GetFrameByName("spindle")
        self._world = self._plant.world_frame()
        self._origin = np.zeros(3)  # the Jacobian's point: the spindle frame's origin
        self._limits = effort_limits(self._plant)
        self._law = HybridLaw(self._gains, self._limits, self._z_ref, self._period)
        self._dims = dims
        self._task = task
        self._start_pose = tuple(dims.start_pose if task is None else task.start_pose)

        self._state = self.DeclareVectorInputPort("scorbot_state", 10)
        cells = ("left", "right") if task is None else task.load_cells
        self._cells = [self.DeclareVectorInputPort(f"{c}_force", 2) for c in cells]
        self._left, self._right = (self._cells + [None, None])[:2]
        self._command = self.DeclareAbstractInputPort("command", AbstractValue.Make(TaskCommand()))
        self._tau_index = self.DeclareDiscreteState(5)
        self._int_index = self.DeclareDiscreteState(6)
        self._sample_index = self.DeclareDiscreteState(10)
        self.DeclareStateOutputPort("joint_torques", self._tau_index)
        self.DeclareStateOutputPort("integrals", self._int_index)
        self.DeclareVectorOutputPort("task_velocity", 3, self._calc_task_velocity)
        self.DeclareStateOutputPort("desired_state", self._sample_index)
        self.DeclareInitializationDiscreteUpdateEvent(self._update)
        self.DeclarePeriodicUnrestrictedUpdateEvent(self._period, 0.0, self._periodic)
        self.DeclareForcedDiscreteUpdateEvent(self._update)  # one update on request (tests)

    @property
    def gains(self) -> HybridGains:
        """The gains (immutable)."""
        return self._gains

    @property
    def period(self) -> float:
        """Update period, s."""
        return self._period

    @property
    def effort_limits(self) -> np.ndarray:
        """Effort limits, base to roll, shape (5,), N·m."""
        return self._limits.copy()

    def intersample_damping(self, q: np.ndarray | None = None) -> np.ndarray:
        """Joint damping for the plant's actuator PD between updates, shape (5,), N·m·s/rad.

        The diagonal of the joint damping the law applies with every planar axis under
        velocity control, ``Jᵀ diag(d_tilt, d_tilt, K_v,θ, K_v,x, K_v,y, d_z) J + D_q``, at
        the joint positions ``q`` (default the task's start pose).

        Parameters
        ----------
        q : numpy.ndarray, shape (5,), optional
            Joint positions, rad.
        """
        if q is None:
            pose = self._start_pose
            if self._task is None:
                q = solve_spindle_ik(pose[0], pose[1], pose[2], self._dims)
            else:
                q = solve_part_ik(self._task, np.asarray(pose), self._dims)
        J, _ = self._kinematics(np.asarray(q, dtype=float))
        g = self._gains
        k_v = g.arrays.k_v
        d = np.array([g.tilt_damping, g.tilt_damping, k_v[2], k_v[0], k_v[1], g.z_damping])
        return np.einsum("ij,i,ij->j", J, d, J) + g.arrays.d_q

    def _kinematics(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """J (6, 5) of the spindle frame (ω then v, world) and X_WS as [R | p] (3, 4), at the
        joint positions q (5,) (the scratch context's velocities are never read)."""
        plant, ctx = self._plant, self._plant_context
        plant.SetPositions(ctx, q)
        J = plant.CalcJacobianSpatialVelocity(
            ctx, JacobianWrtVariable.kV, self._frame_S, self._origin, self._world, self._world
        )
        return J, self._frame_S.CalcPoseInWorld(ctx).GetAsMatrix34()

    def _periodic(self, context: Context, state: State) -> EventStatus:
        return self._update(context, state.get_mutable_discrete_state())

    @timed_update
    def _update(self, context: Context, discrete_state: DiscreteValues) -> EventStatus:
        return self._step(context, discrete_state)

    def _step(self, context: Context, discrete_state: DiscreteValues) -> EventStatus:
        x = self._state.Eval(context)
        if len(self._cells) == 2:
            force = self._left.Eval(context) + self._right.Eval(context)
        else:
            force = self._cells[0].Eval(context)
            for port in self._cells[1:]:
                force = force + port.Eval(context)
        # One float test (a sum is finite only if every term is, barring overflow), on Python
        # floats: a NumPy reduction costs ~10x more here.
        if not math.isfinite(sum(x.tolist()) + sum(force.tolist())):
            _check_finite(x, force)
        J, X_WS = self._kinematics(x[:5])
        tau, integrals = self._law.step(
            self._command.Eval(context),
            # Drake fills discrete_state with the current values before calling an update.
            discrete_state.get_value(self._int_index),
            J,
            x[5:],
            force,
            X_WS,
            self._plant.CalcGravityGeneralizedForces(self._plant_context),
        )
        discrete_state.set_value(self._tau_index, tau)
        discrete_state.set_value(self._int_index, integrals)
        discrete_state.set_value(self._sample_index, x)
        return EventStatus.Succeeded()

    def _calc_task_velocity(self, context: Context, output: BasicVector) -> None:
        x = self._state.Eval(context)
        J, _ = self._kinematics(x[:5])
        twist = J @ x[5:]
        output.SetFromVector(twist[TASK_TWIST])


def _check_finite(x: np.ndarray, force: np.ndarray) -> None:
    """Raise ``RuntimeError`` naming the non-finite input, if any."""
    if not np.all(np.isfinite(x)):
        raise RuntimeError(f"HybridForceVelocityController: non-finite arm state {x}")
    if not np.all(np.isfinite(force)):
        raise RuntimeError(f"HybridForceVelocityController: non-finite support force {force}")


class TaskCommandSchedule(LeafSystem):
    """A scripted command source: the last :class:`TaskCommand` whose start time has passed.

    Stateless: the output is a function of the context's time.

    .. pydrake_system::

        name: TaskCommandSchedule
        output_ports:
        - command

    Ports
    -----
    command (output, abstract TaskCommand)

    Parameters
    ----------
    schedule : sequence of (float, TaskCommand)
        (start time s, command), start times strictly increasing, the first at 0 s.
    """

    def __init__(self, schedule) -> None:
        super().__init__()
        items = [(float(t), c) for t, c in schedule]
        if not items or items[0][0] != 0.0:
            raise ValueError("TaskCommandSchedule: the first command must start at t = 0 s")
        times = [t for t, _ in items]
        if any(b <= a for a, b in zip(times, times[1:])):
            raise ValueError(f"TaskCommandSchedule: start times must increase, got {times}")
        for _, c in items:
            if not isinstance(c, TaskCommand):
                raise TypeError(f"TaskCommandSchedule: expected TaskCommand, got {type(c)!r}")
        self._times = tuple(times)
        self._commands = tuple(c for _, c in items)
        self.DeclareAbstractOutputPort(
            "command", lambda: AbstractValue.Make(TaskCommand()), self._calc
        )

    def _calc(self, context: Context, output: AbstractValue) -> None:
        output.set_value(self._commands[bisect_right(self._times, context.get_time() + 1e-12) - 1])
