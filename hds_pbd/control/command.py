"""The command u(t) of the hybrid force-velocity controller: selection and set-points.

NumPy only (no Drake), so the Discrete Event Controller and the tests can build commands
cheaply. A :class:`TaskCommand` is frozen: it is carried through an abstract port and must
never change after it is made.

Task axes
---------
The task axes are the planar degrees of freedom of the grasped spindle: ``x`` and ``y``
(translation of the spindle frame's origin S, m) and ``theta`` (yaw about world z, rad). By
default x and y are world axes; ``frame_yaw`` turns the x, y pair about world z, e.g. to put
the task x axis along the spindle's axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

__all__ = ["TASK_AXES", "TaskCommand"]

TASK_AXES = ("x", "y", "theta")
"""Names of the task axes, in the order of every 3-vector of this package."""


def _triple(name: str, values, *, selection: bool = False) -> tuple:
    try:
        items = tuple(values)
    except TypeError:
        raise ValueError(f"TaskCommand.{name} needs 3 values, got {values!r}") from None
    if len(items) != 3:
        raise ValueError(f"TaskCommand.{name} needs 3 values, got {len(items)}")
    if selection:
        out = []
        for v in items:
            if v not in (0, 1) or isinstance(v, str):
                raise ValueError(f"TaskCommand.selection entries must be 0 or 1, got {items!r}")
            out.append(int(v))
        return tuple(out)
    out = tuple(float(v) for v in items)
    if not all(math.isfinite(v) for v in out):
        raise ValueError(f"TaskCommand.{name} must be finite, got {out!r}")
    return out


@dataclass(frozen=True)
class TaskCommand:
    """u(t): which task axes are velocity-controlled, and the set-points of every axis.

    Attributes
    ----------
    selection : tuple of int, shape (3,)
        Diagonal of the selection matrix S over (x, y, θ): 1 = velocity-controlled, 0 =
        force-controlled.
    velocity : tuple of float, shape (3,)
        Velocity set-point v_d (m/s, m/s, rad/s); read on the selected axes only.
    force : tuple of float, shape (3,)
        Force set-point F_d (N, N, N·m); read on the force-controlled axes only. It is the
        force the spindle should exert on the supports (= minus the contact force on the
        spindle), the same sign as the support load cells read.
    frame_yaw : float
        Yaw of the task x axis from world x, rad (0: world axes).
    """

    selection: tuple[int, int, int] = (1, 1, 1)
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    frame_yaw: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "selection", _triple("selection", self.selection, selection=True))
        object.__setattr__(self, "velocity", _triple("velocity", self.velocity))
        object.__setattr__(self, "force", _triple("force", self.force))
        yaw = float(self.frame_yaw)
        if not math.isfinite(yaw):
            raise ValueError(f"TaskCommand.frame_yaw must be finite, got {self.frame_yaw!r}")
        object.__setattr__(self, "frame_yaw", yaw)

    def __copy__(self) -> TaskCommand:
        return self

    def __deepcopy__(self, memo: dict) -> TaskCommand:
        # Immutable: Drake's abstract values copy their contents on every Eval of an
        # abstract port; sharing the one instance is safe and saves ~0.1 ms a step.
        return self

    def with_velocity(self, velocity: tuple[float, float, float]) -> TaskCommand:
        """This command with the velocity set-point ``velocity`` (m/s, m/s, rad/s).

        The same as ``TaskCommand(self.selection, velocity, self.force, self.frame_yaw)``
        (and the same ``ValueError`` for a bad velocity), without checking this command's
        fields again: the Discrete Event Controller makes one every update.
        """
        if type(velocity) is not tuple or len(velocity) != 3:
            return TaskCommand(self.selection, velocity, self.force, self.frame_yaw)
        vx, vy, omega = velocity
        isfinite = math.isfinite
        if not (
            type(vx) is float
            and type(vy) is float
            and type(omega) is float
            and isfinite(vx)
            and isfinite(vy)
            and isfinite(omega)
        ):
            return TaskCommand(self.selection, velocity, self.force, self.frame_yaw)
        new = object.__new__(TaskCommand)
        # The fields, and R_WT already computed (it depends on frame_yaw only: the hybrid
        # controller reads it from every new command).
        new.__dict__.update(
            selection=self.selection,
            velocity=velocity,
            force=self.force,
            frame_yaw=self.frame_yaw,
            rotation=self.rotation,
        )
        return new

    @classmethod
    def hold(cls) -> TaskCommand:
        """Every axis velocity-controlled at zero: hold still."""
        return cls()

    @cached_property
    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
        """(selection, velocity, force) as float arrays (3,), and R_WT (2, 2) or ``None``.

        Computed once per command (the controller reads them every period); treat them as
        read-only. R_WT turns task-frame (x, y) into world; ``None`` when ``frame_yaw`` is 0.
        """
        return (
            np.array(self.selection, dtype=float),
            np.array(self.velocity),
            np.array(self.force),
            self.rotation,
        )

    @cached_property
    def rotation(self) -> np.ndarray | None:
        """R_WT (2, 2), which turns task-frame (x, y) into world, or ``None`` when
        ``frame_yaw`` is 0; computed once per command (``arrays[3]`` is this one), without
        the other arrays (the controller's law reads only this one)."""
        if self.frame_yaw == 0.0:
            return None
        c, s = math.cos(self.frame_yaw), math.sin(self.frame_yaw)
        return np.array([[c, -s], [s, c]])

    @property
    def selection_matrix(self) -> np.ndarray:
        """S = diag(selection), shape (3, 3)."""
        return np.diag(np.asarray(self.selection, dtype=float))

    @property
    def force_axes(self) -> tuple[str, ...]:
        """Names of the force-controlled axes."""
        return tuple(a for a, s in zip(TASK_AXES, self.selection) if s == 0)
