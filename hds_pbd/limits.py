"""The physical ranges and the counts every input is checked against, in one place.

Every number read from a file or an option is finite and inside the range its quantity has
here; a value outside is refused before any work, by an :class:`~hds_pbd.errors.InputError`
that prints the range (``must be in [0, 2] (N, force_std)``). ``docs/limits.md`` gives the
same table for users.

The ranges are wide: they hold every setup of the spindle task one could mean (the task's
tolerances are millimetres and its forces tens of newtons), and refuse only what no sensor,
robot or distribution of this task produces (a 1 m support offset, 1e300 N).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

from hds_pbd.errors import InputError

__all__ = [
    "DEFAULT_TIME_LIMIT_S",
    "MAX_EPOCHS",
    "MAX_SEEDS_PER_PRIMITIVE",
    "MAX_SEEDS_PER_SKETCH",
    "MAX_TRIALS",
    "MAX_WORKERS",
    "RANGES",
    "Range",
    "check_count",
    "check_range",
    "default_workers",
]


@dataclass(frozen=True)
class Range:
    """The closed interval ``[lo, hi]`` a quantity may take, and its unit."""

    lo: float
    hi: float
    unit: str

    def text(self) -> str:
        """``[lo, hi] unit``, numbers in their shortest form."""
        return f"[{_short(self.lo)}, {_short(self.hi)}] {self.unit}".rstrip()


def _short(value: float) -> str:
    """A whole number in full (``4294967295``), any other with ``%g``."""
    if float(value).is_integer() and abs(value) < 1e15:
        return str(int(value))
    return f"{value:g}"


RANGES: dict[str, Range] = {
    # Recordings and demonstrations (task frame).
    "time": Range(-1e6, 1e6, "s"),
    "position": Range(-10.0, 10.0, "m"),  # x, y, delta of a recording
    "angle": Range(-100.0, 100.0, "rad"),  # theta of a recording (unwrapped)
    "force": Range(-1e5, 1e5, "N"),  # every force component of a recording
    "length": Range(0.0, 1e3, "m"),  # a demonstrated C-space length
    # Sensor noise (noise files, perturbation files, recording headers).
    "pose_std_position": Range(0.0, 0.1, "m"),
    "pose_std_angle": Range(0.0, 1.0, "rad"),
    "force_std": Range(0.0, 100.0, "N"),
    # Perturbation distributions.
    "support_offset_m": Range(-0.05, 0.05, "m"),
    "spring_scale": Range(0.05, 20.0, ""),
    "friction_scale": Range(0.0, 20.0, ""),
    "grasp_offset_m": Range(-0.05, 0.05, "m"),
    "grasp_yaw_rad": Range(-0.5, 0.5, "rad"),
    # Options.
    "time_limit": Range(0.001, 3600.0, "s"),
    "window": Range(0.0, 60.0, "s"),
    "seed": Range(0, 2**32 - 1, ""),
}
"""Quantity -> its range. The one table the checks and ``docs/limits.md`` state."""

DEFAULT_TIME_LIMIT_S = 60.0
"""Simulated seconds before a closed-loop run fails with ``time limit``: the default of the
execution scenarios (:class:`hds_pbd.execution.Scenario`), hence of ``execute`` and
``experiment`` alike."""

MAX_TRIALS = 10_000
"""Trials per path of one ``experiment`` run."""

MAX_WORKERS = 256
"""Local worker processes of one ``experiment`` run."""

MAX_SEEDS_PER_PRIMITIVE = 100_000
"""Seed poses per contact primitive of one ``task build`` (``--seeds``)."""

MAX_SEEDS_PER_SKETCH = 1_000
"""Demonstrations per sketch of one ``task train-monitor`` (``--seeds``)."""

MAX_EPOCHS = 1_000
"""Passes over the training set of one ``task train-monitor`` (``--epochs``)."""


def default_workers() -> int:
    """The worker processes used when none is asked for: the cores this process may use."""
    try:
        n = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        n = os.cpu_count() or 1
    return max(1, min(n, MAX_WORKERS))


def check_range(
    value: Any,
    quantity: str,
    *,
    source: str | None = None,
    line: int | None = None,
    field: str | None = None,
    shown: Any = None,
) -> float:
    """``value`` as a float when it is a finite number inside ``RANGES[quantity]``.

    Parameters
    ----------
    value
        A number (``bool`` is not one).
    quantity
        A key of :data:`RANGES`.
    source, line, field
        Where the value came from, for the message.
    shown
        The value as the input spelled it (default ``value``), for the message.

    Raises
    ------
    InputError
        Naming the source, line, field and value, and the range.
    """
    rng = RANGES[quantity]
    shown = value if shown is None else shown
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError("not a number", source=source, line=line, field=field, value=shown)
    number = float(value) if not isinstance(value, int) or abs(value) < 2**53 else math.inf
    if not math.isfinite(number):
        raise InputError(
            f"must be finite, in {rng.text()}", source=source, line=line, field=field, value=shown
        )
    if not rng.lo <= number <= rng.hi:
        raise InputError(
            f"must be in {rng.text()} (see docs/limits.md)",
            source=source,
            line=line,
            field=field,
            value=shown,
        )
    return number


def check_count(text: Any, field: str, minimum: int, maximum: int) -> int:
    """A whole number in ``[minimum, maximum]`` from an option's text.

    Raises
    ------
    InputError
        On text that is not a whole number, or one out of range (the range is printed).
    """
    raw = str(text).strip()
    try:
        value = int(raw)
    except ValueError:
        raise InputError("not an integer", field=field, value=str(text)) from None
    if not minimum <= value <= maximum:
        raise InputError(
            f"must be in [{minimum}, {maximum}] (see docs/limits.md)", field=field, value=raw
        )
    return value


COLUMN_QUANTITIES: dict[str, str] = {
    "t": "time",
    "x": "position",
    "y": "position",
    "theta": "angle",
    "delta": "position",
    "fl_x": "force",
    "fl_y": "force",
    "fr_x": "force",
    "fr_y": "force",
}
"""The quantity (a key of :data:`RANGES`) of every numeric column of a recording."""

NOISE_KEYS = ("pose_std", "force_std")
"""The keys of a sensor-noise mapping (noise files, recording headers)."""


def check_noise(
    noise: Any, *, source: str | None = None, line: int | None = None, field: str = "noise"
) -> dict[str, Any]:
    """A sensor-noise mapping checked: ``pose_std`` (4 numbers, m m rad m), ``force_std`` (N).

    Parameters
    ----------
    noise
        ``{"pose_std": [x, y, theta, delta], "force_std": f}``, either key optional.
    source, line, field
        Where it came from, for the message (``field`` prefixes the keys).

    Returns
    -------
    dict
        The keys given, as floats.

    Raises
    ------
    InputError
        On anything but such a mapping, an unknown key, or a value out of its range.
    """
    if not isinstance(noise, dict):
        raise InputError(
            "must be a mapping with pose_std and/or force_std",
            source=source,
            line=line,
            field=field,
            value=noise,
        )
    prefix = f"{field}." if field else ""
    out: dict[str, Any] = {}
    for key in noise:
        if key not in NOISE_KEYS:
            raise InputError(
                f"unknown key (expected {', '.join(NOISE_KEYS)})",
                source=source,
                line=line,
                field=f"{prefix}{key}",
            )
    if "pose_std" in noise:
        pose = noise["pose_std"]
        if not isinstance(pose, list) or len(pose) != 4:
            raise InputError(
                "must be a list of 4 standard deviations [x, y, theta, delta] (m, m, rad, m)",
                source=source,
                line=line,
                field=f"{prefix}pose_std",
                value=pose,
            )
        quantities = ("pose_std_position", "pose_std_position", "pose_std_angle")
        out["pose_std"] = [
            check_range(
                v,
                (*quantities, "pose_std_position")[k],
                source=source,
                line=line,
                field=f"{prefix}pose_std[{k}]",
            )
            for k, v in enumerate(pose)
        ]
    if "force_std" in noise:
        out["force_std"] = check_range(
            noise["force_std"], "force_std", source=source, line=line, field=f"{prefix}force_std"
        )
    return out
