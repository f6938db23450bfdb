"""Perturbation distributions: Drake's ``pydrake.common.schema`` distributions, read with
``yaml_load_typed`` and sampled with a seeded ``RandomGenerator``.

A distribution file (the bundled ``perturbations.yaml``), or the ``perturbations:`` of an
execution scenario (:class:`~hds_pbd.station.scenario.Scenario`), is one
:class:`PerturbationDistribution`; each of its random keys is a number (fixed), a
``!Deterministic {value: v}``, a ``!Uniform {min: lo, max: hi}``, or for the planar ones
(x and y; along and across) a list of 2 numbers, a ``!DeterministicVector {value: [a,
b]}`` or a ``!UniformVector {min: [lo, lo], max: [hi, hi]}``: a possibly stochastic
scenario, as in Drake's ``examples/hardware_sim``. :func:`sample_perturbation` draws one
:class:`Perturbation` from it for a seed, and :func:`perturbed_dimensions` is the task's
dimensions under a draw.

Before this schema the file wrote ``{uniform: [lo, hi]}`` (drawn for x and y alike on the
planar keys); that form is refused with the text to write instead.
"""

import dataclasses as dc
import math
import typing
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydrake.common import RandomGenerator
from pydrake.common.schema import (
    Deterministic,
    DeterministicVector,
    ToDistribution,
    ToDistributionVector,
    Uniform,
    UniformVector,
)

from hds_pbd.errors import InputError
from hds_pbd.limits import check_noise, check_range
from hds_pbd.plant.dimensions import DIMENSIONS, TaskDimensions
from hds_pbd.plant.part_plant import TaskPlantModel
from hds_pbd.safeio import compose_yaml, read_text
from hds_pbd.typed_yaml import load_typed

__all__ = [
    "Perturbation",
    "PerturbationDistribution",
    "PlanarDistribution",
    "ScalarDistribution",
    "load_perturbation_distribution",
    "perturbation_file",
    "perturbed_dimensions",
    "perturbed_task_model",
    "refuse_old_form",
    "sample_perturbation",
]

_PACKAGED_PERTURB = Path(str(resources.files("hds_pbd") / "data" / "perturbations.yaml"))


@dc.dataclass(frozen=True)
class Perturbation:
    """One draw of the task's uncertainties.

    Attributes
    ----------
    support_offset : tuple of float, shape (2,)
        Where the supports are, relative to where the demonstrations and the sensor frame
        put them (x, y), m.
    spring_scale, friction_scale : float
        Factors on the spindle's cap spring stiffness and on every friction coefficient, 1.
    grasp_offset : tuple of float, shape (3,)
        Where the gripper holds the spindle relative to the grasp the controller assumes:
        along the spindle's axis (m), across it (m), turned (rad)
        (:attr:`~hds_pbd.plant.config.GraspConfig.offset`).
    pose_std : tuple of float, shape (4,) or None
        Position sensor noise (x m, y m, θ rad, δ m); ``None`` keeps the plant scenario's.
    force_std : float or None
        Force sensor noise, N; ``None`` keeps the scenario's.
    seed : int
        Sensor noise seed.
    sensor_fault_s : float or None
        From this simulated time on, the position sensor reads NaN (a fault to survive).
    """

    support_offset: tuple[float, float] = (0.0, 0.0)
    spring_scale: float = 1.0
    friction_scale: float = 1.0
    grasp_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    pose_std: tuple[float, float, float, float] | None = None
    force_std: float | None = None
    seed: int = 0
    sensor_fault_s: float | None = None

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready fields."""
        return dc.asdict(self)


def perturbation_file(spec: str | Path) -> Path:
    """The distribution file ``spec`` names: ``"default"`` is the bundled one."""
    return _PACKAGED_PERTURB if str(spec) == "default" else Path(spec)


def perturbed_dimensions(p: Perturbation) -> TaskDimensions:
    """The task's dimensions under ``p``: spring and friction scaled, the supports moved
    (as the robot base moved the other way, the sensor frame staying on the supports)."""
    d = DIMENSIONS
    spindle = dc.replace(
        d.spindle,
        spring_stiffness=d.spindle.spring_stiffness * p.spring_scale,
        friction=d.spindle.friction * p.friction_scale,
    )
    supports = dc.replace(d.supports, friction=d.supports.friction * p.friction_scale)
    bx, by = d.layout.robot_base_xy
    # Moving the supports by +offset relative to robot and sensor frame is the same as
    # moving the robot by -offset and seeing the pose from a frame biased by +offset.
    layout = dc.replace(
        d.layout, robot_base_xy=(bx - p.support_offset[0], by - p.support_offset[1])
    )
    return dc.replace(d, spindle=spindle, supports=supports, layout=layout)


def perturbed_task_model(model: TaskPlantModel, p: Perturbation) -> TaskPlantModel:
    """A built task's plant under ``p``, as :func:`perturbed_dimensions` is the spindle's:
    the compliant element's spring stiffness (if any) and every friction coefficient
    scaled, the fixtures moved by ``support_offset`` (task frame) relative to the robot and
    the sensor frame (the robot base moved the other way; the run biases the sensed pose
    by the offset).

    Parameters
    ----------
    model
        The task's plant (:meth:`~hds_pbd.contact.task_build.TaskDirectory.plant_model`).
    p
        The perturbation.

    Returns
    -------
    TaskPlantModel
        ``model`` itself when ``p`` moves none of these.
    """
    if p.spring_scale == 1.0 and p.friction_scale == 1.0 and not any(p.support_offset):
        return model
    spring = model.spring
    if spring is not None:
        spring = (spring[0] * p.spring_scale, spring[1])
    c, s = math.cos(model.yaw), math.sin(model.yaw)
    ox, oy = (float(v) for v in p.support_offset)
    (bx, by), base_yaw = model.robot_base
    base = ((bx - (c * ox - s * oy), by - (s * ox + c * oy)), base_yaw)
    return dc.replace(
        model,
        spring=spring,
        friction_scale=model.friction_scale * p.friction_scale,
        robot_base=base,
    )


ScalarDistribution = typing.Union[float, Deterministic, Uniform]  # noqa: UP007 (a schema)
"""A random number: a plain number (fixed), ``!Deterministic`` or ``!Uniform``."""

PlanarDistribution = typing.Union[  # noqa: UP007 (a schema)
    np.ndarray, DeterministicVector[2], UniformVector[2]
]
"""A random 2-vector: a list of 2 numbers (fixed), ``!DeterministicVector`` or
``!UniformVector``."""

_PLANAR = ("support_offset_m", "grasp_offset_m")
_SCALAR = ("spring_scale", "friction_scale", "grasp_yaw_rad")


@dc.dataclass
class PerturbationDistribution:
    """The distribution of the task's uncertainties (one perturbation file).

    A key left out is not perturbed (the nominal task, the plant scenario's noise).

    Attributes
    ----------
    support_offset_m : PlanarDistribution or None
        Where the supports are (x, y), relative to where the demonstrations and the
        sensor frame put them, m.
    spring_scale, friction_scale : ScalarDistribution or None
        Factors on the cap spring's stiffness and on every friction coefficient, 1.
    grasp_offset_m : PlanarDistribution or None
        Where the gripper holds the spindle, off the grasp the controller assumes: along
        its axis and across it, m.
    grasp_yaw_rad : ScalarDistribution or None
        The grasp turned about the vertical, rad.
    pose_std : list of float or None
        Position sensor noise (x m, y m, θ rad, δ m), 4 numbers.
    force_std : float or None
        Force sensor noise, N.
    """

    support_offset_m: PlanarDistribution | None = None
    spring_scale: ScalarDistribution | None = None
    friction_scale: ScalarDistribution | None = None
    grasp_offset_m: PlanarDistribution | None = None
    grasp_yaw_rad: ScalarDistribution | None = None
    pose_std: list[float] | None = None
    force_std: float | None = None

    def validate(self, source: str = "PerturbationDistribution") -> None:
        """Raise :class:`~hds_pbd.errors.InputError` naming the key at fault.

        Every fixed value and every end of a ``Uniform`` lies in its range
        (:data:`hds_pbd.limits.RANGES`, the quantity of the key's name), ``min <= max``;
        planar keys have 2 values; the noise is checked as a plant scenario's is.
        """
        for key in (*_PLANAR, *_SCALAR):
            value = getattr(self, key)
            if value is None:
                continue
            n = 2 if key in _PLANAR else 1
            for end, numbers in _ends(value).items():
                numbers = np.atleast_1d(np.asarray(numbers, dtype=float))
                field = f"{key}.{end}" if end else key
                if numbers.shape != (n,):
                    raise InputError(f"needs {n} values, got {numbers.size}", source, field=field)
                for i, v in enumerate(numbers):
                    check_range(
                        float(v),
                        key,
                        source=source,
                        field=f"{field}[{i}]" if n > 1 else field,
                        shown=float(v),
                    )
            if isinstance(value, (Uniform, UniformVector[2])) and np.any(
                np.asarray(value.min) > np.asarray(value.max)
            ):
                raise InputError(
                    f"needs min <= max, got min {_text(value.min)}, max {_text(value.max)}",
                    source,
                    field=key,
                )
        if self.pose_std is not None and not (
            len(self.pose_std) == 4 and all(v >= 0 for v in self.pose_std)
        ):
            raise InputError("needs 4 numbers >= 0", source, field="pose_std", value=self.pose_std)
        if self.force_std is not None and not self.force_std >= 0:
            raise InputError("needs a number >= 0", source, field="force_std", value=self.force_std)
        noise = {k: getattr(self, k) for k in ("pose_std", "force_std")}
        check_noise({k: v for k, v in noise.items() if v is not None}, source=source, field="")


def _ends(value: typing.Any) -> dict[str, typing.Any]:
    """The numbers a distribution is made of, by the key that holds them."""
    if isinstance(value, (Uniform, UniformVector[2])):
        return {"min": value.min, "max": value.max}
    if isinstance(value, (Deterministic, DeterministicVector[2])):
        return {"value": value.value}
    return {"": value}


def _text(v: typing.Any) -> str:
    return str([float(x) for x in v]) if np.ndim(v) else str(float(v))


def load_perturbation_distribution(spec: str | Path) -> PerturbationDistribution:
    """Read a perturbation distribution file (``"default"``: the bundled one).

    Parameters
    ----------
    spec
        A YAML file of :class:`PerturbationDistribution` keys, or ``"default"``.

    Returns
    -------
    PerturbationDistribution

    Raises
    ------
    InputError
        Naming the file, the key and the value: an unknown key, a value of the wrong kind
        or out of its range, ``min > max``, or the old ``{uniform: [lo, hi]}`` form (the
        message gives the text to write now).
    """
    path = perturbation_file(spec)
    source = str(path)
    text = read_text(path)
    root = compose_yaml(text, source)
    if root is None:
        return PerturbationDistribution()
    if not isinstance(root, yaml.MappingNode):
        raise InputError("must be a mapping of perturbation names", source)
    for key, value in root.value:
        refuse_old_form(key, value, source)
    distribution = load_typed(PerturbationDistribution, text, source)
    distribution.validate(source)
    return distribution


def refuse_old_form(key: yaml.Node, value: yaml.Node, source: str, prefix: str = "") -> None:
    """Refuse ``key: {uniform: [lo, hi]}``, saying what to write instead (the key named
    ``prefix + key``: a scenario's ``default.perturbations.``)."""
    if not (
        isinstance(value, yaml.MappingNode)
        and value.tag == "tag:yaml.org,2002:map"
        and any(k.value == "uniform" for k, _ in value.value)
    ):
        return
    lo_hi = next(v for k, v in value.value if k.value == "uniform")
    ends = [n.value for n in lo_hi.value] if isinstance(lo_hi, yaml.SequenceNode) else []
    lo, hi = ends if len(ends) == 2 else ("LO", "HI")
    if key.value in _PLANAR:
        now = f"{key.value}: !UniformVector {{min: [{lo}, {lo}], max: [{hi}, {hi}]}}"
    else:
        now = f"{key.value}: !Uniform {{min: {lo}, max: {hi}}}"
    raise InputError(
        f"the {{uniform: [lo, hi]}} form is no longer read; write `{now}`",
        source,
        line=key.start_mark.line + 1,
        field=f"{prefix}{key.value}",
    )


def sample_perturbation(distribution: PerturbationDistribution | None, seed: int) -> Perturbation:
    """One seeded draw from a distribution (``None``: no perturbation, noise seed ``seed``).

    Parameters
    ----------
    distribution
        What to draw from (:func:`load_perturbation_distribution`).
    seed
        Seeds the draw (a ``pydrake.common.RandomGenerator``) and the sensor noise.

    Returns
    -------
    Perturbation
        Equal seeds give equal draws. The draws go support offset (x, y), spring,
        friction, grasp offset (along, across), grasp yaw: a distribution without the
        grasp keys draws the others as one with them does.
    """
    if distribution is None:
        return Perturbation(seed=int(seed))
    generator = RandomGenerator(int(seed))

    def draw(key: str, default: tuple[float, ...]) -> tuple[float, ...]:
        value = getattr(distribution, key)
        if value is None:
            return default
        if key in _PLANAR:
            return tuple(float(v) for v in ToDistributionVector(value).Sample(generator))
        return (float(ToDistribution(value).Sample(generator)),)

    offset = draw("support_offset_m", (0.0, 0.0))
    (spring,) = draw("spring_scale", (1.0,))
    (friction,) = draw("friction_scale", (1.0,))
    grasp = draw("grasp_offset_m", (0.0, 0.0))
    (yaw,) = draw("grasp_yaw_rad", (0.0,))
    pose_std, force_std = distribution.pose_std, distribution.force_std
    return Perturbation(
        support_offset=offset,
        spring_scale=spring,
        friction_scale=friction,
        grasp_offset=(*grasp, yaw),
        pose_std=None if pose_std is None else tuple(float(v) for v in pose_std),
        force_std=None if force_std is None else float(force_std),
        seed=int(seed),
    )
