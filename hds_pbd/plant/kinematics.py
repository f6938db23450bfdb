"""Scorbot ER-VII kinematics from its DH table: forward kinematics and task-plane IK.

Plain NumPy (no Drake), so it is cheap to call and to test. The grasp puts the spindle
frame S on the tool frame 5 with x_S = x_5 and z_S = -z_5 (the gripper points down and the
spindle lies level in the task plane).
"""

from __future__ import annotations

import math

import numpy as np

from hds_pbd.plant.dimensions import DIMENSIONS, TaskDimensions

__all__ = [
    "ScorbotReachError",
    "X_TOOL_SPINDLE",
    "dh_transform",
    "grasp_offset_transform",
    "scorbot_fk",
    "spindle_pose_from_joints",
    "solve_spindle_ik",
    "world_from_base",
]

X_TOOL_SPINDLE = np.array(
    [[0.0, 1.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
)
"""Pose of the spindle frame S in the tool frame 5 when grasped, homogeneous (4, 4): the
spindle axis x_S along y_5, z_S = -z_5, origin at the tool point."""


def grasp_offset_transform(offset) -> np.ndarray:
    """The spindle frame where it is held, in the frame where it should be, homogeneous (4, 4).

    A grasp off by ``offset`` puts the spindle frame S at ``X_TOOL_SPINDLE @
    grasp_offset_transform(offset)`` in the tool frame instead of ``X_TOOL_SPINDLE``.

    Parameters
    ----------
    offset : array_like, shape (3,)
        Along the spindle's axis x_S (m), across it in the task plane y_S (m), and a turn
        about z_S (rad; z_S points up when the gripper points down, so it adds to the
        spindle's task-plane angle θ).
    """
    dx, dy, yaw = (float(v) for v in offset)
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0, dx], [s, c, 0.0, dy], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])


class ScorbotReachError(ValueError):
    """A task-plane pose the Scorbot cannot reach with the gripper pointing down."""


def dh_transform(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """Standard DH link transform Rz(θ)·Tz(d)·Tx(a)·Rx(α), homogeneous (4, 4).

    Parameters
    ----------
    theta, alpha : float
        rad.
    d, a : float
        m.
    """
    ct, st = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def scorbot_fk(q: np.ndarray, dims: TaskDimensions = DIMENSIONS) -> np.ndarray:
    """Tool frame 5 in base frame 0 from the DH table.

    Parameters
    ----------
    q : array_like, shape (5,)
        Joint positions base, shoulder, elbow, pitch, roll, rad.

    Returns
    -------
    numpy.ndarray
        X_05, homogeneous (4, 4), m.
    """
    q = np.asarray(q, dtype=float).reshape(5)
    X = np.eye(4)
    for theta, (d, a, alpha) in zip(q, dims.scorbot.dh_table, strict=True):
        X = X @ dh_transform(theta, d, a, alpha)
    return X


def world_from_base(dims: TaskDimensions = DIMENSIONS) -> np.ndarray:
    """Robot base frame 0 in world, X_W0, homogeneous (4, 4), m."""
    lay = dims.layout
    c, s = math.cos(lay.robot_base_yaw), math.sin(lay.robot_base_yaw)
    X = np.eye(4)
    X[:2, :2] = [[c, -s], [s, c]]
    X[:2, 3] = lay.robot_base_xy
    return X


def spindle_pose_from_joints(q: np.ndarray, dims: TaskDimensions = DIMENSIONS) -> np.ndarray:
    """Spindle frame S in world, X_WS, for a grasp with the spindle on the tool frame.

    Parameters
    ----------
    q : array_like, shape (5,)
        Joint positions, rad.

    Returns
    -------
    numpy.ndarray
        X_WS, homogeneous (4, 4), m.
    """
    return world_from_base(dims) @ scorbot_fk(q, dims) @ X_TOOL_SPINDLE


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def solve_spindle_ik(
    x: float,
    y: float,
    theta: float,
    dims: TaskDimensions = DIMENSIONS,
    *,
    z: float | None = None,
    elbow_up: bool = True,
) -> np.ndarray:
    """Scorbot joint positions that put the grasped spindle at a task-plane pose.

    The gripper points straight down (θ2 + θ3 + θ4 = 0) and the wrist roll sets the yaw.

    Parameters
    ----------
    x, y : float
        Spindle-frame origin in world, m.
    theta : float
        Spindle yaw in world, rad.
    z : float, optional
        Height of the spindle axis, m; default the task plane.
    elbow_up : bool
        Elbow above the shoulder–wrist line (the usual Scorbot posture).

    Returns
    -------
    numpy.ndarray
        q, shape (5,), rad, within the joint limits.

    Raises
    ------
    ScorbotReachError
        The wrist centre is out of the arm's reach, or a joint limit is violated; the message
        names the pose and the joint.
    """
    sb = dims.scorbot
    z = dims.layout.spindle_height if z is None else z
    pose_txt = f"spindle pose (x={x:.4f} m, y={y:.4f} m, theta={theta:.4f} rad, z={z:.4f} m)"
    # Wrist centre: the tool point is on the spindle axis; the wrist is tool_length above it.
    p_W = np.array([x, y, z + sb.tool_length, 1.0])
    p_0 = np.linalg.solve(world_from_base(dims), p_W)
    q1 = math.atan2(p_0[1], p_0[0])
    r = math.hypot(p_0[0], p_0[1]) - sb.a1
    h = p_0[2] - sb.d1
    c3 = (r * r + h * h - sb.a2**2 - sb.a3**2) / (2.0 * sb.a2 * sb.a3)
    if not -1.0 <= c3 <= 1.0:
        reach = math.hypot(r, h)
        raise ScorbotReachError(
            f"{pose_txt} is out of reach: the wrist centre is {reach:.4f} m from the shoulder, "
            f"the arm reaches {abs(sb.a2 - sb.a3):.4f} m to {sb.a2 + sb.a3:.4f} m"
        )
    q3 = math.acos(c3)
    if elbow_up:
        q3 = -q3
    q2 = math.atan2(h, r) - math.atan2(sb.a3 * math.sin(q3), sb.a2 + sb.a3 * math.cos(q3))
    q4 = -(q2 + q3)
    q_no_roll = np.array([q1, q2, q3, q4, 0.0])
    R = scorbot_fk(q_no_roll, dims)[:3, :3]
    R_W = world_from_base(dims)[:3, :3] @ R
    yaw0 = math.atan2(R_W[1, 1], R_W[0, 1])  # yaw of y_5, which carries the spindle axis
    # z_5 points down, so a positive roll turns x_5 (and the spindle) clockwise seen from above.
    q5 = _wrap(yaw0 - theta)
    q = np.array([q1, q2, q3, q4, q5])
    lo, hi = sb.lower_limits, sb.upper_limits
    for i, spec in enumerate(sb.joints):
        if not lo[i] - 1e-12 <= q[i] <= hi[i] + 1e-12:
            raise ScorbotReachError(
                f"{pose_txt} violates the {spec.name} joint limit: needs "
                f"{math.degrees(q[i]):.2f} deg, limits [{spec.lower_deg:.2f}, "
                f"{spec.upper_deg:.2f}] deg"
            )
    return q
