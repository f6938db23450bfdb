"""The scenario of a closed-loop run: one typed tree of the loop's settings.

:class:`Scenario` is one entry of the bundled ``execution.yaml``, read with Drake's
``yaml_load_typed`` (:func:`hds_pbd.typed_yaml.load_typed`, which imports Drake on its
first call), as Drake's ``examples/hardware_sim`` reads its scenario: the plant scenario's
name, then one section per concern, each a dataclass: ``periods`` (the HDS blocks' update
periods), ``process_monitor``, ``planner`` (the Event Path Planner), ``controller`` (the
Discrete Event Controller and its commands) and ``run`` (the limits and outcome checks of a
run), and the task's perturbations: a
:class:`~hds_pbd.station.perturbations.PerturbationDistribution` written inline, or none.
Importing this module imports ``pydrake.common`` (the distributions' schema), so the
command line's start-up leaves it to the commands that run (:mod:`hds_pbd.execution`
loads it on first use).

A run draws its perturbations from a perturbation file when it is given one (``execute``
and ``experiment``'s ``--perturb``, :attr:`hds_pbd.execution.TrialSpec.perturb`), which
replaces the scenario's; without one, from the scenario's. Where neither gives any,
``execute`` runs unperturbed and ``experiment`` draws from the bundled
``perturbations.yaml``. None of the bundled scenarios has perturbations of its own.

Every field's name is unique in the tree, so that :func:`load_scenario` takes overrides by
field name alone (``time_limit_s=3.0`` reaches ``run``), as the experiment's trials give
them.

No ``from __future__ import annotations`` here: Drake's loader reads the dataclass fields'
types, which must be types, not strings.
"""

import dataclasses as dc
import math
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from hds_pbd.contact.monitor_api import DEFAULT_MONITOR, MONITOR_KINDS
from hds_pbd.errors import InputError
from hds_pbd.limits import DEFAULT_TIME_LIMIT_S
from hds_pbd.safeio import compose_yaml, read_text
from hds_pbd.station.perturbations import PerturbationDistribution, refuse_old_form
from hds_pbd.systems.periods import HDS_PERIOD_S

__all__ = [
    "EXECUTION_SCENARIOS",
    "ControllerConfig",
    "PeriodsConfig",
    "PlannerConfig",
    "ProcessMonitorConfig",
    "RunConfig",
    "Scenario",
    "load_scenario",
]

EXECUTION_SCENARIOS = Path(
    str(resources.files("hds_pbd") / "data" / "scenarios" / "execution.yaml")
)
"""The bundled execution scenarios (``default`` and others), inside the installed package."""


@dc.dataclass
class PeriodsConfig:
    """The update periods of the HDS blocks.

    Attributes
    ----------
    monitor_period_s, planner_period_s, dec_period_s, controller_period_s : float
        Update periods of the HDS blocks, s; default
        :data:`~hds_pbd.systems.periods.HDS_PERIOD_S` each (the event logger and the
        support localiser run at the monitor's).
    """

    monitor_period_s: float = HDS_PERIOD_S
    planner_period_s: float = HDS_PERIOD_S
    dec_period_s: float = HDS_PERIOD_S
    controller_period_s: float = HDS_PERIOD_S


@dc.dataclass
class ProcessMonitorConfig:
    """The Process Monitor and what it reads.

    Attributes
    ----------
    monitor : str
        ``"geometric"`` or ``"learned"`` (see :func:`~hds_pbd.contact.monitors.make_monitor`).
    localise : bool
        Put a :class:`~hds_pbd.systems.SupportLocaliser` between the pose sensor and the
        Process Monitor and Discrete Event Controller: the supports' offset relative to
        the sensor frame is estimated from the recognised contacts and taken off the
        sensed pose they read.
    """

    monitor: str = DEFAULT_MONITOR
    localise: bool = True


@dc.dataclass
class PlannerConfig:
    """The Event Path Planner: its costs, and how it learns and recovers during a run.

    Attributes
    ----------
    cost_model : str
        ``"path-length"`` or ``"measured-time"``.
    exploration : bool
        Plan with exploration on (W_u = 0.3) or off (W_u = 1000).
    failure_factor : float
        The planner multiplies the cost of a planned event by this each time it fails:
        another event pre-empts it, or it stalls (>= 1; 1: no learning during the run).
    confirm_s : float
        The planner counts a pre-empted event as failed (``failure_factor``) only once the
        pre-empting formation has lasted this long, so that the monitor's flickers cost no
        penalties, s.
    restart_s : float
        The Event Path Planner's ``restart_after_s``: after this long without reaching a
        formation nearer the goal than any before, the robot retraces its way back to
        where it started and tries again (with what the support localiser has learned
        meanwhile), s; ``.inf``: never. Shorter than ``stuck_s``, which then counts
        afresh from the return.
    max_restarts : int
        At most this many restarts per run.
    """

    cost_model: str = "path-length"
    exploration: bool = False
    failure_factor: float = 4.0
    confirm_s: float = 0.2
    restart_s: float = 8.0
    max_restarts: int = 2


@dc.dataclass
class ControllerConfig:
    """The Discrete Event Controller and the commands it issues.

    Attributes
    ----------
    speed_scale : float
        Multiplies the demonstrated speeds in the synthesised commands, 1.
    stall_s : float
        The Discrete Event Controller's ``stall_after_s``: a commanded motion completed
        and held this long with no event counts as a failure of the planned event, and the
        planner replans with it penalised (``failure_factor``), s.
    undemonstrated : str
        How the Discrete Event Controller commands an event never demonstrated:
        ``"witness"`` (a line between the two formations' witness poses) or ``"local"``
        (from the contact geometry at the sensed pose). ``local`` makes the event the
        monitor reports, and so fails where the monitor misreads: on the first 10 seeded
        perturbed trials of the reliability path it seated 7 against ``witness``'s 10,
        while it rescued 5 of 6 runs that ``witness`` loses with the head's end face on
        the left support's corner (B-ab).
    reach_m : float
        The Discrete Event Controller's ``reach_m``: a planned event is commanded from its
        demonstrations only when one of them passes within this C-space distance of the
        robot (m); otherwise the motion under way carries on (``.inf``: always).
    compression_gain : float
        The Discrete Event Controller's ``compression_gain``: where the demonstrations
        pushed the spindle's cap in and the sensed compression δ is short of theirs, the
        push is raised by this times the shortfall, N/m (0: off). 600 N/m is four times
        the cap's nominal spring rate (150 N/m): with a spring 20 % stiffer than
        demonstrated, it brings the compression within 20 % of the shortfall it would
        otherwise have.
    """

    speed_scale: float = 0.5
    stall_s: float = 2.0
    undemonstrated: str = "witness"
    reach_m: float = 0.01
    compression_gain: float = 600.0


@dc.dataclass
class RunConfig:
    """When a run ends, and how often that is checked.

    Attributes
    ----------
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
    max_force_n : float
        A sensed support force above this ends the run with ``excessive force``, N.
    check_s : float
        Interval at which the outcome conditions are checked and the timeline logged, s.
    """

    time_limit_s: float = DEFAULT_TIME_LIMIT_S
    goal_hold_s: float = 1.0
    stuck_s: float = 12.0
    max_force_n: float = 40.0
    check_s: float = 0.01


@dc.dataclass
class Scenario:
    """How a run is set up (one entry of the bundled ``execution.yaml``).

    The schema of :func:`load_scenario` (``yaml_load_typed``): a scenario sets any of these
    fields and any field of the sections, the others keep the defaults; an unknown key, or
    one in the wrong section, is an error.

    For example, a scenario of longer runs on harsher perturbations of its own::

        stressed:
          run: {time_limit_s: 90.0}
          perturbations:
            support_offset_m: !UniformVector {min: [-0.003, -0.003], max: [0.003, 0.003]}
            spring_scale: !Uniform {min: 0.6, max: 1.4}

    Attributes
    ----------
    plant : str
        Plant scenario name in the bundled ``plant.yaml`` (a ``scorbot`` one).
    periods : PeriodsConfig
        The HDS blocks' update periods.
    process_monitor : ProcessMonitorConfig
        The Process Monitor (``monitor``) and the support localiser (``localise``).
    planner : PlannerConfig
        The Event Path Planner.
    controller : ControllerConfig
        The Discrete Event Controller and its commands.
    run : RunConfig
        A run's limits and outcome checks.
    perturbations : PerturbationDistribution or None
        The task's uncertainties, drawn anew for each run's seed (the keys and tags of a
        perturbation file: ``!Uniform``, ``!UniformVector``, ``!Deterministic``); ``None``:
        none. A perturbation file given to the run replaces them.
    """

    plant: str = "scorbot_weld"
    periods: PeriodsConfig = dc.field(default_factory=PeriodsConfig)
    process_monitor: ProcessMonitorConfig = dc.field(default_factory=ProcessMonitorConfig)
    planner: PlannerConfig = dc.field(default_factory=PlannerConfig)
    controller: ControllerConfig = dc.field(default_factory=ControllerConfig)
    run: RunConfig = dc.field(default_factory=RunConfig)
    perturbations: PerturbationDistribution | None = None

    def validate(self, source: str = "Scenario") -> None:
        """Raise :class:`~hds_pbd.errors.InputError` naming the field at fault
        (``section.field``)."""
        for name, section in _SECTION_OF.items():
            value = getattr(getattr(self, section), name) if section else getattr(self, name)
            if name == "restart_s" or not name.endswith(("_s", "_n", "scale")):
                continue
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InputError(
                    f"must be a positive number, got {value!r}", source, field=_path(name)
                )
        planner, controller = self.planner, self.controller
        if not (isinstance(planner.failure_factor, (int, float)) and planner.failure_factor >= 1):
            raise InputError(
                f"must be a number >= 1, got {planner.failure_factor!r}",
                source,
                field=_path("failure_factor"),
            )
        if not (isinstance(controller.reach_m, (int, float)) and controller.reach_m > 0):
            raise InputError(
                f"must be a positive number (.inf: off), got {controller.reach_m!r}",
                source,
                field=_path("reach_m"),
            )
        gain = controller.compression_gain
        if not (isinstance(gain, (int, float)) and math.isfinite(gain) and gain >= 0):
            raise InputError(
                f"must be a number >= 0 (0: off), got {gain!r}",
                source,
                field=_path("compression_gain"),
            )
        if not (isinstance(planner.restart_s, (int, float)) and planner.restart_s > 0):
            raise InputError(
                f"must be a positive number (.inf: never), got {planner.restart_s!r}",
                source,
                field=_path("restart_s"),
            )
        restarts = planner.max_restarts
        if not (isinstance(restarts, int) and not isinstance(restarts, bool) and restarts >= 0):
            raise InputError(
                f"must be a whole number >= 0, got {restarts!r}",
                source,
                field=_path("max_restarts"),
            )
        for name, value in (
            ("exploration", planner.exploration),
            ("localise", self.process_monitor.localise),
        ):
            if not isinstance(value, bool):
                raise InputError(f"must be true or false, got {value!r}", source, field=_path(name))
        for name, choices in _CHOICES.items():
            value = getattr(getattr(self, _SECTION_OF[name]), name)
            if value not in choices:
                allowed = ", ".join(repr(c) for c in choices[:-1]) + f" or {choices[-1]!r}"
                raise InputError(f"must be {allowed}, got {value!r}", source, field=_path(name))
        if self.perturbations is not None:
            try:
                self.perturbations.validate(source)
            except InputError as e:
                where = f"perturbations.{e.field}" if e.field else "perturbations"
                raise dc.replace(e, field=where) from None


_SECTIONS: dict[str, type] = {
    f.name: f.type for f in dc.fields(Scenario) if dc.is_dataclass(f.type)
}
"""The sections of a :class:`Scenario`: field name -> its dataclass."""

_SECTION_OF: dict[str, str] = {
    **{f.name: "" for f in dc.fields(Scenario) if f.name not in _SECTIONS},
    **{f.name: s for s, cls in _SECTIONS.items() for f in dc.fields(cls)},
}
"""Every settable field of a :class:`Scenario` -> the section that holds it (``""``: the
scenario itself). The names are unique in the tree: an override by name finds its place."""

_CHOICES: dict[str, tuple[str, ...]] = {
    "undemonstrated": ("local", "witness"),
    "monitor": MONITOR_KINDS,
    "cost_model": ("path-length", "measured-time"),  # CostModel's values
}
"""The :class:`Scenario` fields that name one of a few choices, and the choices."""


def _path(name: str) -> str:
    """Where field ``name`` is in the tree: ``section.name`` (or ``name`` at the top)."""
    section = _SECTION_OF[name]
    return f"{section}.{name}" if section else name


def load_scenario(
    name: str = "default", path: str | Path | None = None, **overrides: Any
) -> Scenario:
    """Read execution scenario ``name`` from a YAML file (default the bundled one).

    The scenario (a top-level key of the file) is read into :class:`Scenario` with Drake's
    ``yaml_load_typed``: the keys it leaves out keep the defaults, an unknown key, a key
    in the wrong section or a value of the wrong type is an error; ``overrides`` are
    applied on top, and the whole is checked by :meth:`Scenario.validate`.

    Parameters
    ----------
    name
        The scenario: a top-level key of the file.
    path
        The scenario file (default :data:`EXECUTION_SCENARIOS`).
    **overrides
        Field values that replace the scenario's, by field name alone (each name is in one
        section: ``time_limit_s=3.0`` sets ``run.time_limit_s``).

    Returns
    -------
    Scenario

    Raises
    ------
    InputError
        Unknown scenario or field, a field out of its section, or a bad value (the
        message names file, line where there is one, and field).
    """
    from hds_pbd.typed_yaml import load_typed

    path = Path(path) if path is not None else EXECUTION_SCENARIOS
    text = read_text(path)
    # The node tree, not the data: an inline distribution's tags (!Uniform) are Drake's.
    root = compose_yaml(text, str(path))
    mapping = root.value if isinstance(root, yaml.MappingNode) else []
    entries = {k.value: v for k, v in mapping if isinstance(k, yaml.ScalarNode)}
    if name not in entries:
        known = ", ".join(sorted(entries)) if entries else "none"
        raise InputError(f"no scenario {name!r} (known: {known})", str(path))
    node = entries[name]
    if node.tag == "tag:yaml.org,2002:null":  # a scenario of defaults only
        scenario = Scenario()
    elif not isinstance(node, yaml.MappingNode):
        raise InputError("must be a mapping of fields", str(path), field=name)
    else:
        _check_placement(node, name, str(path))
        scenario = load_typed(Scenario, text, str(path), child_name=name)
    for key, value in overrides.items():
        if key not in _SECTION_OF:
            raise InputError(
                f"unknown field (known: {', '.join(sorted(_SECTION_OF))})",
                str(path),
                field=f"{name}.{key}",
            )
        section = _SECTION_OF[key]
        if section:
            value = dc.replace(getattr(scenario, section), **{key: value})
            key = section
        scenario = dc.replace(scenario, **{key: value})
    scenario.validate(str(path))
    return scenario


def _check_placement(node: yaml.MappingNode, name: str, source: str) -> None:
    """Refuse a key of scenario ``name`` that is a field of another place in the tree
    (``stuck_s`` at the top, ``stall_s`` under ``run``), saying where it belongs, and an
    inline distribution in the old ``{uniform: [lo, hi]}`` form."""
    places = {
        **_SECTION_OF,
        **dict.fromkeys(_SECTIONS, ""),
        **{f.name: "perturbations" for f in dc.fields(PerturbationDistribution)},
    }
    stack = [("", node)]
    while stack:
        here, mapping = stack.pop()
        if not isinstance(mapping, yaml.MappingNode):
            continue
        for key, value in mapping.value:
            home = places.get(key.value) if isinstance(key, yaml.ScalarNode) else None
            if home is None:
                continue  # unknown, or "<<": the typed loader's to refuse
            if home != here:
                where = f"section {home}" if home else "the scenario's top level"
                full = f"{home}.{key.value}" if home else key.value
                raise InputError(
                    f"misplaced: it belongs in {where} ({name}.{full})",
                    source,
                    line=key.start_mark.line + 1,
                    field=f"{name}.{here}.{key.value}" if here else f"{name}.{key.value}",
                )
            if not here and key.value in _SECTIONS:
                stack.append((key.value, value))
            elif not here and key.value == "perturbations" and isinstance(value, yaml.MappingNode):
                for k, v in value.value:
                    refuse_old_form(k, v, source, prefix=f"{name}.perturbations.")
                stack.append((key.value, value))
