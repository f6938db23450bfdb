"""Sensors of a planar task: the part's pose in the task plane and the fixtures' load cells.

Their defaults are the spindle task's (body ``spindle_tube``, joint ``spindle_cap_slider``,
load cells under the ``left`` and ``right`` supports); a task built from a task model
names its own (:class:`~hds_pbd.plant.part_plant.TaskPlantModel`).

Both are stateless LeafSystems: a reading is the plant's signal plus zero-mean Gaussian noise,
held for one sensor period, a pure function of the seed and the time
(:mod:`hds_pbd.plant.noise`).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, Context, LeafSystem, ValueProducer

from hds_pbd.plant.noise import NoiseStream, check_noise_block, noise_sample

__all__ = ["SpindlePoseSensor", "SupportForceSensor", "check_noise_block", "noise_sample"]


def _R_TW(task_frame: tuple[float, float, float] | None) -> np.ndarray | None:
    """Rotation (3, 3) of world into the task frame ``(x m, y m, yaw rad)``; ``None`` for a
    task frame with the world's axes (nothing to rotate: the readings stay bit for bit)."""
    if task_frame is None or float(task_frame[2]) == 0.0:
        return None
    c, s = math.cos(task_frame[2]), math.sin(task_frame[2])
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


class SpindlePoseSensor(LeafSystem):
    """The part's pose in the task plane: (x m, y m, θ rad, δ m).

    .. pydrake_system::

        name: SpindlePoseSensor
        input_ports:
        - body_poses
        - state
        output_ports:
        - spindle_pose
        - true_pose

    Stateless: the outputs are functions of the inputs and of time (the noise is a pure
    function of the seed and the sample-and-hold period the time falls in).

    Input ports
    -----------
    body_poses : list of RigidTransform
        The plant's ``body_poses`` output.
    state : vector
        The plant's full state output (δ is read from it).

    Output ports
    ------------
    spindle_pose : vector (4,)
        Pose plus noise.
    true_pose : vector (4,)
        Pose without noise (for analysis; a controller reads ``spindle_pose``).

    Parameters
    ----------
    plant : MultibodyPlant
        The plant of the task (the part body ``body``, its compliant element's joint
        ``slider``).
    pose_std : numpy.ndarray, shape (4,)
        Noise standard deviations of x (m), y (m), θ (rad), δ (m).
    seed : int
        Noise seed.
    period : float
        Noise sample-and-hold period, s.
    noise_block : int
        Periods of noise drawn at once (see the module docstring); 1 = the per-period stream.
    body : str
        The part body, whose frame is the part frame.
    slider : str or None
        The prismatic joint of the compliant element (δ is its position); ``None`` for a
        rigid part (δ = 0).
    task_frame : tuple of (float, float, float), optional
        The task frame's origin (m) and yaw (rad) in world; the pose is reported in it.
        Default: the world's.

    ``true_pose`` reads a cache entry of the pose; ``spindle_pose`` computes the pose in its
    own calculation (one Python call per evaluation; the same numbers).
    """

    def __init__(
        self,
        plant: MultibodyPlant,
        pose_std: np.ndarray,
        *,
        seed: int = 0,
        period: float = 0.001,
        noise_block: int = 1,
        body: str = "spindle_tube",
        slider: str | None = "spindle_cap_slider",
        task_frame: tuple[float, float, float] | None = None,
    ) -> None:
        super().__init__()
        self._tube_index = int(plant.GetBodyByName(body).index())
        self._cap_q_index = (
            plant.GetJointByName(slider).position_start() if slider is not None else None
        )
        self._origin = None
        if task_frame is not None and (task_frame[0], task_frame[1]) != (0.0, 0.0):
            self._origin = np.array([float(task_frame[0]), float(task_frame[1])])
        self._R_TW = _R_TW(task_frame)
        self._std = np.asarray(pose_std, dtype=float).reshape(4)
        self._seed = int(seed)
        self._period = float(period)
        self._noise = NoiseStream(self._seed, self._period, self._std, noise_block)
        self._body_poses = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()])
        )
        self._state = self.DeclareVectorInputPort(
            "state", plant.num_positions() + plant.num_velocities()
        )
        self._pose_cache = self.DeclareCacheEntry(
            "true spindle pose (x, y, theta, delta)",
            _value_producer(4, self._calc_pose),
            {self._body_poses.ticket(), self._state.ticket()},
        )
        pose_ticket = self._pose_cache.ticket()
        # The measured pose is computed in its own calculation (not from the cache entry that
        # true_pose reads): one Python call per evaluation instead of two.
        self.DeclareVectorOutputPort(
            "spindle_pose",
            4,
            self._calc_measured,
            {self._body_poses.ticket(), self._state.ticket(), self.time_ticket()},
        )
        self.DeclareVectorOutputPort("true_pose", 4, self._calc_true, {pose_ticket})

    @property
    def noise_block(self) -> int:
        """Periods of noise drawn at once."""
        return self._noise._block

    def _true(self, context: Context) -> np.ndarray:
        M = self._body_poses.Eval(context)[self._tube_index].GetAsMatrix34()
        delta = (
            self._state.Eval(context)[self._cap_q_index] if self._cap_q_index is not None else 0.0
        )
        if self._origin is not None or self._R_TW is not None:  # world → task frame
            p = M[:2, 3] - (self._origin if self._origin is not None else 0.0)
            if self._R_TW is not None:
                M = self._R_TW @ M
                p = self._R_TW[:2, :2] @ p
            return np.array([p[0], p[1], math.atan2(M[1, 0], M[0, 0]), delta])
        return np.array([M[0, 3], M[1, 3], math.atan2(M[1, 0], M[0, 0]), delta])

    def _calc_pose(self, context: Context, value: AbstractValue) -> None:
        value.set_value(self._true(context))

    def _calc_true(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._pose_cache.Eval(context))

    def _calc_measured(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._true(context) + self._noise.at(context.get_time()))


class SupportForceSensor(LeafSystem):
    """Load cells under the fixtures: force of the environment on each, (x, y), N.

    The reading is minus the reaction force of the fixture's weld joint (the joint holds the
    fixture against contact and gravity), rotated into the task frame's axes (the world's by
    default); gravity has no x, y part. The plant's reaction port is sampled, so a reading
    reports the last completed step.

    .. pydrake_system::

        name: SupportForceSensor
        input_ports:
        - reaction_forces
        output_ports:
        - left_force
        - right_force
        - forces

    Stateless: the outputs are functions of the input and of time (as the pose sensor's).

    Input ports
    -----------
    reaction_forces : list of SpatialForce
        The plant's ``reaction_forces`` output.

    Output ports
    ------------
    <fixture>_force : vector (2,)
        x, y force on each fixture plus noise, N (the spindle's: ``left_force``,
        ``right_force``).
    forces : vector (2 n,)
        All n readings in ``fixtures`` order, (x, y) each, N: one Python call per
        evaluation where the ports above take n + 1 (split it with a ``Demultiplexer``, as
        :func:`~hds_pbd.plant.builders.AddSupportForceSplit` does).

    Parameters
    ----------
    plant : MultibodyPlant
        The plant of the task (a weld joint ``<fixture>_support_weld`` per fixture).
    force_std : float
        Noise standard deviation of each component, N.
    seed : int
        Noise seed (offset by 7919 from a pose sensor's with the same seed).
    period : float
        Noise sample-and-hold period, s.
    noise_block : int
        Periods of noise drawn at once (see the module docstring); 1 = the per-period stream.
    fixtures : tuple of str
        The fixtures on load cells, in the order of ``forces``.
    task_frame : tuple of (float, float, float), optional
        The task frame's origin (m) and yaw (rad) in world: the readings are in its axes.

    The ``<fixture>_force`` ports read one cache entry (all readings computed together,
    once per step); ``forces`` computes them in its own calculation.
    """

    def __init__(
        self,
        plant: MultibodyPlant,
        force_std: float,
        *,
        seed: int = 0,
        period: float = 0.001,
        noise_block: int = 1,
        fixtures: tuple[str, ...] = ("left", "right"),
        task_frame: tuple[float, float, float] | None = None,
    ) -> None:
        super().__init__()
        if not fixtures:
            raise ValueError("SupportForceSensor needs at least one fixture on a load cell")
        context = plant.CreateDefaultContext()
        n = 2 * len(fixtures)
        R_TW = _R_TW(task_frame)
        # Reaction on each weld (3,) -> minus its x, y in rows 2k, 2k + 1 of the vector of
        # readings (small products: cheaper than stacking the forces).
        self._indices: list[int] = []
        self._maps: list[np.ndarray] = []
        for k, name in enumerate(fixtures):
            joint = plant.GetJointByName(f"{name}_support_weld")
            R = joint.frame_on_child().CalcPoseInWorld(context).rotation().matrix()
            if R_TW is not None:
                R = R_TW @ R
            minus_R = np.zeros((n, 3))
            minus_R[2 * k : 2 * k + 2] = -R[:2]
            self._indices.append(int(joint.index()))
            self._maps.append(minus_R)
        self._std = np.full(n, float(force_std))
        self._seed = int(seed) + 7919  # decorrelated from a pose sensor with the same seed
        self._period = float(period)
        # One n-vector of noise per period: components 2k, 2k + 1 for fixture k.
        self._noise = NoiseStream(self._seed, self._period, self._std, noise_block)
        self._reactions = self.DeclareAbstractInputPort(
            "reaction_forces", AbstractValue.Make([SpatialForce()])
        )
        self._forces = self.DeclareCacheEntry(
            f"support forces ({', '.join(f'{f} x, y' for f in fixtures)}) with noise",
            _value_producer(n, self._calc_forces),
            {self._reactions.ticket(), self.time_ticket()},
        )
        ticket = {self._forces.ticket()}
        for k, name in enumerate(fixtures):
            self.DeclareVectorOutputPort(f"{name}_force", 2, self._slice_calc(k), ticket)
        self.DeclareVectorOutputPort(
            "forces", n, self._calc_both, {self._reactions.ticket(), self.time_ticket()}
        )

    @property
    def noise_block(self) -> int:
        """Periods of noise drawn at once."""
        return self._noise._block

    def _readings(self, context: Context) -> np.ndarray:
        reactions = self._reactions.Eval(context)
        total = self._maps[0] @ reactions[self._indices[0]].translational()
        for minus_R, index in zip(self._maps[1:], self._indices[1:], strict=True):
            total = total + minus_R @ reactions[index].translational()
        return total + self._noise.at(context.get_time())

    def _calc_forces(self, context: Context, value: AbstractValue) -> None:
        value.set_value(self._readings(context))

    def _calc_both(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._readings(context))

    def _slice_calc(self, k: int):
        def calc(context: Context, output: BasicVector) -> None:
            output.SetFromVector(self._forces.Eval(context)[2 * k : 2 * k + 2])

        return calc


def _value_producer(size: int, calc):
    """A cache entry's producer of a float array (size,) computed by ``calc(context, value)``."""
    return ValueProducer(allocate=lambda: AbstractValue.Make(np.zeros(size)), calc=calc)
