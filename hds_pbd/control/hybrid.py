"""Hybrid force-velocity control law (Raibert & Craig), as plain NumPy.

The :class:`~hds_pbd.systems.hybrid_controller.HybridForceVelocityController` LeafSystem wraps
these functions; they take and return arrays only, so they test in microseconds.

The law, per controller period h
--------------------------------
Task axes (x, y, θ) in the task frame T (world x, y turned by ``frame_yaw``; θ is yaw):

* velocity axes (S = 1): ``F_v = K_v (v_d − v) + K_p ∫(v_d − v) dt``;
* force axes (S = 0):    ``F_f = F_d + K_f (F_d − F) + K_i ∫(F_d − F) dt − D_f v``;
* planar command:        ``F_T = S F_v + (I − S) F_f``.

The integral terms are the "if needed" part of the law: ``K_p`` is a stiffness on the
accumulated velocity error, so that a velocity axis does not drift under a steady contact
load (a pure ``K_v`` is a damper); ``K_i`` removes the steady force error left by friction
and joint damping. An axis's integral is reset while the axis is in the other mode, and each
integral is clamped so that its term stays within a limit (anti-windup). The force axis θ has
no measured moment (the load cells give forces only), so it is feed-forward ``F_d`` plus
damping.

z and the tilt of the spindle (roll, pitch) are held by stiff task-space PD around the task
plane and the level attitude. The joint torques are

``τ = sat(Jᵀ W + g(q) − D_q q̇)``

with ``W`` the spatial wrench (moment, force) on the spindle frame's origin in world, ``J``
its spatial-velocity Jacobian (6, 5), ``g(q)`` the gravity compensation torques and ``D_q``
joint damping, saturated at the effort limits.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import NamedTuple

import numpy as np

from hds_pbd.control.command import TaskCommand

__all__ = [
    "HybridGains",
    "HybridLaw",
    "IntegralState",
    "TASK_TWIST",
    "hold_wrench",
    "joint_torques",
    "planar_command",
    "spatial_wrench",
    "task_rotation",
    "tilt_error",
    "update_integrals",
]


class _GainArrays(NamedTuple):
    k_v: np.ndarray
    k_p: np.ndarray
    v_lim: np.ndarray
    k_f: np.ndarray
    k_i: np.ndarray
    f_lim: np.ndarray
    d_f: np.ndarray
    d_q: np.ndarray


def _t3(*v: float) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


_AXIS_GAINS = (
    "velocity",
    "velocity_integral",
    "velocity_integral_limit",
    "force",
    "force_integral",
    "force_integral_limit",
    "force_damping",
)
"""The HybridGains fields with one value per task axis (x, y, θ)."""


@dataclass(frozen=True)
class HybridGains:
    """Gains of the hybrid force-velocity controller; 3-tuples are over (x, y, θ).

    Attributes
    ----------
    velocity : tuple of float
        K_v, velocity error → force: N·s/m, N·s/m, N·m·s/rad.
    velocity_integral : tuple of float
        K_p, accumulated velocity error (a position error) → force: N/m, N/m, N·m/rad.
    velocity_integral_limit : tuple of float
        Bound on |∫(v_d − v) dt|: m, m, rad.
    force : tuple of float
        K_f, proportional force feedback, 1 (θ has no measured moment: its value is unused).
    force_integral : tuple of float
        K_i, integral force feedback, 1/s.
    force_integral_limit : tuple of float
        Bound on |K_i ∫(F_d − F) dt|: N, N, N·m.
    force_damping : tuple of float
        D_f, damping of the force-controlled axes: N·s/m, N·s/m, N·m·s/rad.
    z_stiffness, z_damping : float
        Height hold, N/m and N·s/m.
    tilt_stiffness, tilt_damping : float
        Level-attitude hold (roll and pitch of the spindle), N·m/rad and N·m·s/rad.
    joint_damping : tuple of float, shape (5,)
        D_q, N·m·s/rad, base to roll.

    Notes
    -----
    The defaults suit the Scorbot holding the spindle at a 1 ms (or 2 ms) update, and at
    5 ms with SAP's implicit damping between updates (:mod:`hds_pbd.systems.
    hybrid_controller`; explicit alone, the velocity axes' damping is unstable at 5 ms). Apparent
    task-space inertias near the start pose (diagonal of (J M⁻¹ Jᵀ)⁻¹) are about x 3–4 kg,
    y 0.8 kg, z 4 kg, yaw 0.018 kg·m², tilt 0.04 kg·m²; every explicit gain keeps
    gain·h/inertia (damping) and gain·h²/inertia (stiffness) well below 1. Velocity axes:
    K_v/m ≈ 100–400 1/s, so a velocity set-point is reached in a few tens of ms; K_p keeps a
    velocity axis within millimetres (milliradians) under contact loads, and its limit
    bounds the push of a velocity axis blocked by contact at K_v|v_d| + K_p·limit
    (12 N for 10 mm/s in x). Force axes: with
    K_f = 0.5 and K_i = 20 1/s a 3 N set-point on the support settles in ≈ 0.1 s;
    D_f = 100 N·s/m bounds the free-space approach of a force axis at
    ((1 + K_f)|F_d| + K_i-limit) / D_f (≈ 0.1 m/s for 3 N) and halves the impact peak
    against a 40 N·s/m damping.
    """

    velocity: tuple[float, float, float] = (300.0, 300.0, 3.0)
    velocity_integral: tuple[float, float, float] = (3000.0, 3000.0, 30.0)
    velocity_integral_limit: tuple[float, float, float] = (0.003, 0.003, 0.02)
    force: tuple[float, float, float] = (0.5, 0.5, 0.0)
    force_integral: tuple[float, float, float] = (20.0, 20.0, 0.0)
    force_integral_limit: tuple[float, float, float] = (5.0, 5.0, 1.0)
    force_damping: tuple[float, float, float] = (100.0, 100.0, 0.5)
    z_stiffness: float = 10000.0
    z_damping: float = 200.0
    tilt_stiffness: float = 200.0
    tilt_damping: float = 3.0
    joint_damping: tuple[float, ...] = field(default=(0.5, 0.5, 0.4, 0.1, 0.02))

    def __post_init__(self) -> None:
        for name in _AXIS_GAINS:
            values = tuple(getattr(self, name))
            if len(values) != 3:
                raise ValueError(f"HybridGains.{name} needs 3 values, got {len(values)}")
            object.__setattr__(self, name, _t3(*values))
        damping = tuple(float(v) for v in self.joint_damping)
        if len(damping) != 5:
            raise ValueError(f"HybridGains.joint_damping needs 5 values, got {len(damping)}")
        object.__setattr__(self, "joint_damping", damping)
        scalars = ("z_stiffness", "z_damping", "tilt_stiffness", "tilt_damping")
        everything = [v for n in scalars for v in (getattr(self, n),)]
        for name in (*_AXIS_GAINS, "joint_damping"):
            everything.extend(getattr(self, name))
        if not all(np.isfinite(v) and v >= 0.0 for v in everything):
            raise ValueError("HybridGains: every gain and limit must be finite and >= 0")

    @property
    def force_integral_bound(self) -> np.ndarray:
        """Bound on |∫(F_d − F) dt| per axis, ``force_integral_limit / K_i`` (0 if K_i = 0)."""
        k_i = np.asarray(self.force_integral)
        lim = np.asarray(self.force_integral_limit)
        return np.divide(lim, k_i, out=np.zeros(3), where=k_i > 0.0)

    @cached_property
    def arrays(self) -> _GainArrays:
        """The 3-vector gains and bounds as float arrays, computed once; read-only."""
        return _GainArrays(
            k_v=np.array(self.velocity),
            k_p=np.array(self.velocity_integral),
            v_lim=np.array(self.velocity_integral_limit),
            k_f=np.array(self.force),
            k_i=np.array(self.force_integral),
            f_lim=self.force_integral_bound,
            d_f=np.array(self.force_damping),
            d_q=np.array(self.joint_damping),
        )


@dataclass(frozen=True)
class IntegralState:
    """The controller's integrators, task frame, over (x, y, θ).

    Attributes
    ----------
    velocity : numpy.ndarray, shape (3,)
        ∫(v_d − v) dt on the velocity axes: m, m, rad (0 on force axes).
    force : numpy.ndarray, shape (3,)
        ∫(F_d − F) dt on the force axes: N·s, N·s, N·m·s (0 on velocity axes).
    """

    velocity: np.ndarray
    force: np.ndarray

    @classmethod
    def zero(cls) -> IntegralState:
        """Both integrators at zero."""
        return cls(np.zeros(3), np.zeros(3))


def task_rotation(frame_yaw: float) -> np.ndarray:
    """R_WT over (x, y, θ): world-from-task for planar 3-vectors, shape (3, 3).

    Parameters
    ----------
    frame_yaw : float
        Yaw of the task x axis from world x, rad.
    """
    c, s = np.cos(frame_yaw), np.sin(frame_yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _task_frame(
    command: TaskCommand, velocity_W: np.ndarray, force_W: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Task velocity and measured force in the task frame; θ's force is its set-point."""
    _, _, F_d, rot = command.arrays
    v = np.array(velocity_W, dtype=float).reshape(3)
    F = np.array([force_W[0], force_W[1], F_d[2]], dtype=float)
    if rot is not None:
        v[:2] = rot.T @ v[:2]
        F[:2] = rot.T @ F[:2]
    return v, F


def update_integrals(
    command: TaskCommand,
    gains: HybridGains,
    integrals: IntegralState,
    velocity_W: np.ndarray,
    force_W: np.ndarray,
    dt: float,
) -> IntegralState:
    """Advance the integrators by one controller period.

    Parameters
    ----------
    command : TaskCommand
    gains : HybridGains
    integrals : IntegralState
        Before the period.
    velocity_W : numpy.ndarray, shape (3,)
        Task velocity (v_x m/s, v_y m/s, ω_z rad/s), world axes.
    force_W : numpy.ndarray, shape (2,)
        Measured force of the spindle on the supports (F_x, F_y), world, N.
    dt : float
        Period, s.

    Returns
    -------
    IntegralState
        After the period: each axis's integral in the other mode is zero, and each is
        clamped to its limit (``velocity_integral_limit``; ``force_integral_limit / K_i``).
    """
    sel, v_d, F_d, _ = command.arrays
    g = gains.arrays
    v, F = _task_frame(command, velocity_W, force_W)
    vel = np.minimum(np.maximum(integrals.velocity + (v_d - v) * dt, -g.v_lim), g.v_lim)
    frc = np.minimum(np.maximum(integrals.force + (F_d - F) * dt, -g.f_lim), g.f_lim)
    return IntegralState(vel * sel, frc * (1.0 - sel))


def planar_command(
    command: TaskCommand,
    gains: HybridGains,
    integrals: IntegralState,
    velocity_W: np.ndarray,
    force_W: np.ndarray,
) -> np.ndarray:
    """The planar part of the wrench on the spindle: S F_v + (I − S) F_f, world axes.

    Parameters
    ----------
    command : TaskCommand
    gains : HybridGains
    integrals : IntegralState
    velocity_W : numpy.ndarray, shape (3,)
        Task velocity (v_x m/s, v_y m/s, ω_z rad/s), world axes.
    force_W : numpy.ndarray, shape (2,)
        Measured force of the spindle on the supports (F_x, F_y), world, N.

    Returns
    -------
    numpy.ndarray, shape (3,)
        (f_x N, f_y N, m_z N·m) the arm applies to the spindle at S, world axes.
    """
    sel, v_d, F_d, rot = command.arrays
    g = gains.arrays
    v, F = _task_frame(command, velocity_W, force_W)
    F_vel = g.k_v * (v_d - v) + g.k_p * integrals.velocity
    F_frc = F_d + g.k_f * (F_d - F) + g.k_i * integrals.force - g.d_f * v
    out = sel * F_vel + (1.0 - sel) * F_frc
    if rot is not None:
        out[:2] = rot @ out[:2]
    return out


def tilt_error(R_WS: np.ndarray) -> np.ndarray:
    """Rotation (x, y components, world) that would level the spindle, rad (small angles).

    The spindle is level when its frame's z axis is world z; the error is ``z_S × z_W``,
    whose z component is zero.

    Parameters
    ----------
    R_WS : numpy.ndarray, shape (3, 3)
        Spindle frame orientation in world.

    Returns
    -------
    numpy.ndarray, shape (2,)
        rad.
    """
    R = np.asarray(R_WS)
    return np.array([R[1, 2], -R[0, 2]])  # z_S × (0, 0, 1)


def hold_wrench(
    gains: HybridGains,
    z_error: float,
    v_z: float,
    tilt: np.ndarray,
    omega_xy: np.ndarray,
) -> tuple[float, np.ndarray]:
    """Stiff PD holding the task-plane height and the level attitude.

    Parameters
    ----------
    z_error : float
        z_ref − z of the spindle frame origin, m.
    v_z : float
        Its z velocity, m/s.
    tilt : numpy.ndarray, shape (2,)
        :func:`tilt_error`, rad.
    omega_xy : numpy.ndarray, shape (2,)
        Angular velocity about world x, y, rad/s.

    Returns
    -------
    f_z : float
        N.
    m_xy : numpy.ndarray, shape (2,)
        N·m.
    """
    f_z = gains.z_stiffness * z_error - gains.z_damping * v_z
    m_xy = gains.tilt_stiffness * np.asarray(tilt) - gains.tilt_damping * np.asarray(omega_xy)
    return float(f_z), m_xy


def spatial_wrench(planar: np.ndarray, f_z: float, m_xy: np.ndarray) -> np.ndarray:
    """Assemble Drake's spatial-force order (m_x, m_y, m_z, f_x, f_y, f_z), shape (6,)."""
    return np.array([m_xy[0], m_xy[1], planar[2], planar[0], planar[1], f_z])


def joint_torques(
    J: np.ndarray,
    wrench: np.ndarray,
    gravity: np.ndarray,
    qdot: np.ndarray,
    joint_damping: np.ndarray,
    effort_limits: np.ndarray,
) -> np.ndarray:
    """τ = sat(Jᵀ W + g − D_q q̇).

    Parameters
    ----------
    J : numpy.ndarray, shape (6, n)
        Spatial-velocity Jacobian of the spindle frame (ω then v), world, per joint velocity.
    wrench : numpy.ndarray, shape (6,)
        Spatial force on the spindle frame's origin (moment N·m, then force N), world.
    gravity : numpy.ndarray, shape (n,)
        Gravity compensation torques (minus the generalized gravity forces), N·m.
    qdot : numpy.ndarray, shape (n,)
        Joint velocities, rad/s.
    joint_damping : numpy.ndarray, shape (n,)
        N·m·s/rad.
    effort_limits : numpy.ndarray, shape (n,)
        N·m; each torque is clipped to ±limit.

    Returns
    -------
    numpy.ndarray, shape (n,)
        N·m.
    """
    tau = J.T @ wrench + gravity - np.asarray(joint_damping) * qdot
    limits = np.asarray(effort_limits, dtype=float)
    return np.minimum(np.maximum(tau, -limits), limits)


TASK_TWIST = np.array([3, 4, 2])
"""Indices of the task axes (x, y, θ) in a spatial velocity (ω_x, ω_y, ω_z, v_x, v_y, v_z)."""
TASK_TWIST.flags.writeable = False


class HybridLaw:
    """The whole law of one controller period in one pass, for the controller's update.

    The same arithmetic, operation for operation, as :func:`update_integrals`,
    :func:`planar_command`, :func:`tilt_error`, :func:`hold_wrench`, :func:`spatial_wrench`
    and :func:`joint_torques` in turn (the same numbers, to the bit), but the per-axis part
    on Python floats, with the task frame computed once and the gains unpacked once at
    construction: on 3-vectors, a NumPy call costs more than the arithmetic it does, and
    the controller runs this every millisecond.

    Parameters
    ----------
    gains : HybridGains
    effort_limits : numpy.ndarray, shape (n,)
        N·m.
    z_ref : float
        Height of the spindle frame origin to hold, m.
    dt : float
        Controller period, s.
    """

    __slots__ = ("gains", "dt", "z_ref", "_axes", "_hold", "_tau")

    def __init__(
        self, gains: HybridGains, effort_limits: np.ndarray, z_ref: float, dt: float
    ) -> None:
        g = gains.arrays
        self.gains = gains
        self.dt = float(dt)
        self.z_ref = float(z_ref)
        # Per task axis: K_v, K_p, velocity-integral bound, K_f, K_i, force-integral bound, D_f.
        columns = (g.k_v, g.k_p, g.v_lim, g.k_f, g.k_i, g.f_lim, g.d_f)
        self._axes = tuple(tuple(float(c[i]) for c in columns) for i in range(3))
        self._hold = (
            gains.tilt_stiffness,
            gains.tilt_damping,
            gains.z_stiffness,
            gains.z_damping,
        )
        tau_max = np.asarray(effort_limits, dtype=float).copy()
        self._tau = (-tau_max, tau_max, g.d_q)

    def step(
        self,
        command: TaskCommand,
        integrals: np.ndarray,
        J: np.ndarray,
        qdot: np.ndarray,
        force_W: np.ndarray,
        X_WS: np.ndarray,
        gravity_forces: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """One period: the joint torques and the integrators after it.

        Parameters
        ----------
        command : TaskCommand
        integrals : numpy.ndarray, shape (6,)
            ∫(v_d − v) dt (m, m, rad) then ∫(F_d − F) dt (N·s, N·s, N·m·s), task frame,
            before the period.
        J : numpy.ndarray, shape (6, n)
            Spatial-velocity Jacobian of the spindle frame (ω then v), world.
        qdot : numpy.ndarray, shape (n,)
            Joint velocities, rad/s.
        force_W : numpy.ndarray, shape (2,)
            Measured force of the spindle on the supports (F_x, F_y), world, N.
        X_WS : numpy.ndarray, shape (3, 4)
            Pose of the spindle frame in world, [R_WS | p_WSo], m.
        gravity_forces : numpy.ndarray, shape (n,)
            Generalized gravity forces τ_g(q), N·m (compensated by −τ_g).

        Returns
        -------
        tau : numpy.ndarray, shape (n,)
            N·m, within the effort limits.
        integrals : numpy.ndarray, shape (6,)
            After the period (see :func:`update_integrals`).
        """
        rot = command.rotation
        dt = self.dt
        twist = J @ qdot
        w_x, w_y, w_z, v_x, v_y, v_z = twist.tolist()
        # Task-frame velocity and force (θ's force is its set-point), as _task_frame.
        if rot is None:
            v = (v_x, v_y, w_z)
            F_x, F_y = force_W.tolist()
        else:
            v = (*(rot.T @ np.array([v_x, v_y])).tolist(), w_z)
            F_x, F_y = (rot.T @ force_W).tolist()
        F = (F_x, F_y, command.force[2])
        held = integrals.tolist()
        new_v, new_f, planar = [], [], []
        for (k_v, k_p, v_lim, k_f, k_i, f_lim, d_f), s, v_d, F_d, v_i, F_i, h_v, h_f in zip(
            self._axes,
            command.selection,
            command.velocity,
            command.force,
            v,
            F,
            held[:3],
            held[3:],
        ):
            e_v = v_d - v_i
            e_f = F_d - F_i
            i_v = min(max(h_v + e_v * dt, -v_lim), v_lim) * s
            i_f = min(max(h_f + e_f * dt, -f_lim), f_lim) * (1.0 - s)
            new_v.append(i_v)
            new_f.append(i_f)
            F_vel = k_v * e_v + k_p * i_v
            F_frc = F_d + k_f * e_f + k_i * i_f - d_f * v_i
            planar.append(s * F_vel + (1.0 - s) * F_frc)
        if rot is not None:
            planar[:2] = (rot @ np.array(planar[:2])).tolist()
        tilt_k, tilt_d, z_k, z_d = self._hold
        W = np.array(
            [
                tilt_k * X_WS[1, 2] - tilt_d * w_x,
                tilt_k * -X_WS[0, 2] - tilt_d * w_y,
                planar[2],
                planar[0],
                planar[1],
                z_k * (self.z_ref - X_WS[2, 3]) - z_d * v_z,
            ]
        )
        tau_min, tau_max, d_q = self._tau
        tau = J.T @ W - gravity_forces - d_q * qdot
        return np.minimum(np.maximum(tau, tau_min), tau_max), np.array(new_v + new_f)
