"""The scenario of a closed-loop run: the loop's settings.

:class:`Scenario` is one entry of the bundled ``execution.yaml`` (periods, limits,
options), read with Drake's ``yaml_load_typed`` (:func:`hds_pbd.typed_yaml.load_typed`,
which imports Drake on its first call). The task's perturbations (their distribution, one
draw of them, the perturbed task) are in :mod:`hds_pbd.station.perturbations`. Importing
this module imports no Drake.

No ``from __future__ import annotations`` here: Drake's loader reads the dataclass fields'
types, which must be types, not strings.
"""

import dataclasses as dc
import math
from importlib import resources
from pathlib import Path
from typing import Any

from hds_pbd.contact.monitor_api import DEFAULT_MONITOR, MONITOR_KINDS
from hds_pbd.errors import InputError
from hds_pbd.limits import DEFAULT_TIME_LIMIT_S
from hds_pbd.safeio import load_yaml, read_text
from hds_pbd.systems.periods import HDS_PERIOD_S

__all__ = [
    "EXECUTION_SCENARIOS",
    "Scenario",
    "load_scenario",
]

EXECUTION_SCENARIOS = Path(
    str(resources.files("hds_pbd") / "data" / "scenarios" / "execution.yaml")
)
"""The bundled execution scenarios (``default`` and others), inside the installed package."""


@dc.dataclass
class Scenario:
    """How a run is set up (one entry of the bundled ``execution.yaml``).

    The schema of :func:`load_scenario` (``yaml_load_typed``): a scenario sets any
    of these fields, the others keep the defaults below; an unknown key is an error.

    Attributes
    ----------
    plant : str
        Plant scenario name in the bundled ``plant.yaml`` (a ``scorbot`` one).
    monitor : str
        ``"geometric"`` or ``"learned"`` (see :func:`~hds_pbd.contact.monitors.make_monitor`).
    monitor_period_s, planner_period_s, dec_period_s, controller_period_s : float
        Update periods of the HDS blocks, s; default
        :data:`~hds_pbd.systems.periods.HDS_PERIOD_S` each (the event logger and the
        support localiser run at the monitor's).
    speed_scale : float
        Multiplies the demonstrated speeds in the synthesised commands, 1.
    time_limit_s : float
        Simulated time after which a run fails with ``time limit``, s (default
        :data:`hds_pbd.limits.DEFAULT_TIME_LIMIT_S`).
    goal_hold_s : float
        How long the goal formation must be held for success, s.
    stuck_s : float
        A run in which no event is recognised for this long fails with ``stuck``, and
        one that has not reached a formation nearer the goal than any before for this long
        (going round between formations) fails with ``no progress``, s. Nearer: a lower
        cost-to-go in the disposition's own plan, before any failure penalties.
    stall_s : float
        The Discrete Event Controller's ``stall_after_s``: a commanded motion completed
        and held this long with no event counts as a failure of the planned event, and the
        planner replans with it penalised (``failure_factor``), s.
    confirm_s : float
        The planner counts a pre-empted event as failed (``failure_factor``) only once the
        pre-empting formation has lasted this long, so that the monitor's flickers cost no
        penalties, s.
    undemonstrated : str
        How the Discrete Event Controller commands an event never demonstrated:
        ``"witness"`` (a line between the two formations' witness poses) or ``"local"``
        (from the contact geometry at the sensed pose). ``local`` makes the event the
        monitor reports, and so fails where the monitor misreads: on the first 10 seeded
        perturbed trials of the reliability path it seated 7 against ``witness``'s 10,
        while it rescued 5 of 6 runs that ``witness`` loses with the head's end face on
        the left support's corner (B-ab).
    max_force_n : float
        A sensed support force above this ends the run with ``excessive force``, N.
    exploration : bool
        Plan with exploration on (W_u = 0.3) or off (W_u = 1000).
    cost_model : str
        ``"path-length"`` or ``"measured-time"``.
    check_s : float
        Interval at which the outcome conditions are checked and the timeline logged, s.
    failure_factor : float
        The planner multiplies the cost of a planned event by this each time it fails:
        another event pre-empts it, or it stalls (>= 1; 1: no learning during the run).
    compression_gain : float
        The Discrete Event Controller's ``compression_gain``: where the demonstrations
        pushed the spindle's cap in and the sensed compression δ is short of theirs, the
        push is raised by this times the shortfall, N/m (0: off). 600 N/m is four times
        the cap's nominal spring rate (150 N/m): with a spring 20 % stiffer than
        demonstrated, it brings the compression within 20 % of the shortfall it would
        otherwise have.
    reach_m : float
        The Discrete Event Controller's ``reach_m``: a planned event is commanded from its
        demonstrations only when one of them passes within this C-space distance of the
        robot (m); otherwise the motion under way carries on (``.inf``: always).
    restart_s : float
        The Event Path Planner's ``restart_after_s``: after this long without reaching a
        formation nearer the goal than any before, the robot retraces its way back to
        where it started and tries again (with what the support localiser has learned
        meanwhile), s; ``.inf``: never. Shorter than ``stuck_s``, which then counts
        afresh from the return.
    max_restarts : int
        At most this many restarts per run.
    localise : bool
        Put a :class:`~hds_pbd.systems.SupportLocaliser` between the pose sensor and the
        Process Monitor and Discrete Event Controller: the supports' offset relative to
        the sensor frame is estimated from the recognised contacts and taken off the
        sensed pose they read.
    """

    plant: str = "scorbot_weld"
    monitor: str = DEFAULT_MONITOR
    monitor_period_s: float = HDS_PERIOD_S
    planner_period_s: float = HDS_PERIOD_S
    dec_period_s: float = HDS_PERIOD_S
    controller_period_s: float = HDS_PERIOD_S
    speed_scale: float = 0.5
    time_limit_s: float = DEFAULT_TIME_LIMIT_S
    goal_hold_s: float = 1.0
    stuck_s: float = 12.0
    stall_s: float = 2.0
    confirm_s: float = 0.2
    undemonstrated: str = "witness"
    max_force_n: float = 40.0
    exploration: bool = False
    cost_model: str = "path-length"
    check_s: float = 0.01
    failure_factor: float = 4.0
    reach_m: float = 0.01
    compression_gain: float = 600.0
    restart_s: float = 8.0
    max_restarts: int = 2
    localise: bool = True

    def validate(self, source: str = "Scenario") -> None:
        """Raise :class:`~hds_pbd.errors.InputError` naming the field at fault."""
        for f in dc.fields(self):
            value = getattr(self, f.name)
            if f.name == "restart_s":
                continue
            if f.name.endswith(("_s", "_n", "scale")) and not (
                isinstance(value, (int, float)) and math.isfinite(value) and value > 0
            ):
                raise InputError(f"must be a positive number, got {value!r}", source, field=f.name)
        if not (isinstance(self.failure_factor, (int, float)) and self.failure_factor >= 1):
            raise InputError(
                f"must be a number >= 1, got {self.failure_factor!r}",
                source,
                field="failure_factor",
            )
        if not (isinstance(self.reach_m, (int, float)) and self.reach_m > 0):
            raise InputError(
                f"must be a positive number (.inf: off), got {self.reach_m!r}",
                source,
                field="reach_m",
            )
        if not (
            isinstance(self.compression_gain, (int, float))
            and math.isfinite(self.compression_gain)
            and self.compression_gain >= 0
        ):
            raise InputError(
                f"must be a number >= 0 (0: off), got {self.compression_gain!r}",
                source,
                field="compression_gain",
            )
        if not (isinstance(self.restart_s, (int, float)) and self.restart_s > 0):
            raise InputError(
                f"must be a positive number (.inf: never), got {self.restart_s!r}",
                source,
                field="restart_s",
            )
        if not (
            isinstance(self.max_restarts, int)
            and not isinstance(self.max_restarts, bool)
            and self.max_restarts >= 0
        ):
            raise InputError(
                f"must be a whole number >= 0, got {self.max_restarts!r}",
                source,
                field="max_restarts",
            )
        for name in ("exploration", "localise"):
            if not isinstance(getattr(self, name), bool):
                raise InputError(
                    f"must be true or false, got {getattr(self, name)!r}", source, field=name
                )
        for name, choices in _CHOICES.items():
            value = getattr(self, name)
            if value not in choices:
                allowed = ", ".join(repr(c) for c in choices[:-1]) + f" or {choices[-1]!r}"
                raise InputError(f"must be {allowed}, got {value!r}", source, field=name)


_CHOICES: dict[str, tuple[str, ...]] = {
    "undemonstrated": ("local", "witness"),
    "monitor": MONITOR_KINDS,
    "cost_model": ("path-length", "measured-time"),  # CostModel's values
}
"""The :class:`Scenario` fields that name one of a few choices, and the choices."""


def load_scenario(
    name: str = "default", path: str | Path | None = None, **overrides: Any
) -> Scenario:
    """Read execution scenario ``name`` from a YAML file (default the bundled one).

    The scenario (a top-level key of the file) is read into :class:`Scenario` with
    Drake's ``yaml_load_typed``: the keys it leaves out keep the defaults, an unknown key
    or a value of the wrong type is an error; ``overrides`` (field names) are applied on
    top, and the whole is checked by :meth:`Scenario.validate`.

    Parameters
    ----------
    name
        The scenario: a top-level key of the file.
    path
        The scenario file (default :data:`EXECUTION_SCENARIOS`).
    **overrides
        Field values that replace the scenario's.

    Returns
    -------
    Scenario

    Raises
    ------
    InputError
        Unknown scenario or field, or a bad value (the message names file and field).
    """
    from hds_pbd.typed_yaml import load_typed

    path = Path(path) if path is not None else EXECUTION_SCENARIOS
    text = read_text(path)
    data = load_yaml(text, str(path)) or {}
    if not isinstance(data, dict) or name not in data:
        known = ", ".join(sorted(data)) if isinstance(data, dict) else "none"
        raise InputError(f"no scenario {name!r} (known: {known})", str(path))
    if data[name] is None:  # a scenario of defaults only
        config = Scenario()
    elif not isinstance(data[name], dict):
        raise InputError("must be a mapping of fields", str(path), field=name)
    else:
        config = load_typed(Scenario, text, str(path), child_name=name)
    names = {f.name for f in dc.fields(Scenario)}
    for key in overrides:
        if key not in names:
            raise InputError(
                f"unknown field (known: {', '.join(sorted(names))})",
                str(path),
                field=f"{name}.{key}",
            )
    config = dc.replace(config, **overrides)
    config.validate(str(path))
    return config
