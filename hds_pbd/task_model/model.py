"""The task model's frozen dataclasses: part, fixtures, workspace, grasp, goal, sensors.

All lengths are in metres, angles in radians, masses in kilograms.
"""

from __future__ import annotations

from dataclasses import dataclass

from hds_pbd.task_model.polygons import turns

__all__ = [
    "AssemblyTask",
    "Compliance",
    "Edge",
    "Fixture",
    "Goal",
    "Grasp",
    "Material",
    "Part",
    "Piece",
    "Region",
    "Sensors",
    "Vertex",
    "Workspace",
]


@dataclass(frozen=True)
class Vertex:
    """One outline vertex: ``name``, position ``xy`` (m; part frame or task plane), what
    it is (free text, may be empty) and whether the name was generated."""

    name: str
    xy: tuple[float, float]
    description: str = ""
    generated: bool = False


@dataclass(frozen=True)
class Edge:
    """One outline side, between outline vertices ``start`` and ``end`` (indices).

    Its contact parameter runs from 0 at ``start`` to 1 at ``end``: ``end = start + 1``
    (cyclically) for a counter-clockwise edge, the other way for a clockwise one.
    """

    name: str
    start: int
    end: int
    description: str = ""
    generated: bool = False


@dataclass(frozen=True)
class Material:
    """Contact properties of a body.

    Attributes
    ----------
    friction
        Static and dynamic Coulomb coefficient, 1.
    hydroelastic
        ``"compliant"`` or ``"rigid"``.
    hydroelastic_modulus
        Pa (compliant only, else 0).
    resolution_hint
        Hydroelastic mesh resolution hint, m (compliant only, else 0).
    relaxation_time
        SAP dissipation time scale, s.
    hunt_crossley_dissipation
        s/m (used by the TAMSI and lagged solvers, ignored by SAP).
    hydroelastic_margin
        Drake's hydroelastic margin, m (0: none): contact is looked for this far before the
        surfaces meet, which keeps a flat face sliding on another from chattering.
    """

    friction: float
    hydroelastic: str
    hydroelastic_modulus: float
    resolution_hint: float
    relaxation_time: float
    hunt_crossley_dissipation: float
    hydroelastic_margin: float = 0.0


@dataclass(frozen=True)
class Compliance:
    """The part's axial compliant element (a spring-loaded cap).

    Attributes
    ----------
    vertices
        Indices of the part vertices carried by it; they move by δ along ``direction``.
    direction
        Unit vector in the part frame, shape (2,).
    stroke
        δ ∈ [0, stroke], m.
    stiffness
        Spring rate, N/m.
    preload
        Spring extension at δ = 0, m (the force at δ is stiffness·(δ + preload)).
    damping
        Viscous damping of the joint, N·s/m.
    mass, length, overlap_margin
        The element's mass (kg), length along ``direction`` and the distance from the part
        body's end to the element's face at δ = 0 (m), for the body models; ``None`` where
        the file gives none.
    """

    vertices: tuple[int, ...]
    direction: tuple[float, float]
    stroke: float
    stiffness: float
    preload: float
    damping: float
    mass: float | None
    length: float | None
    overlap_margin: float | None


@dataclass(frozen=True)
class Part:
    """The moving part: a convex outline in its own frame.

    Attributes
    ----------
    name
        Its name.
    vertices
        Counter-clockwise.
    edges
        ``edges[k]`` from vertex k to vertex k + 1.
    shape
        ``"extrusion"`` (the outline extruded by ``height``) or ``"cylinder"`` (along the
        part's x axis, of radius half the outline's extent in y).
    height
        Extrusion height, m (``None`` for a cylinder).
    mass
        kg (without the compliant element).
    material
        Contact properties.
    compliance
        The compliant element, or ``None`` for a rigid part.
    """

    name: str
    vertices: tuple[Vertex, ...]
    edges: tuple[Edge, ...]
    shape: str
    height: float | None
    mass: float
    material: Material
    compliance: Compliance | None

    @property
    def points(self) -> tuple[tuple[float, float], ...]:
        """Vertex positions in the part frame, m."""
        return tuple(v.xy for v in self.vertices)

    @property
    def half_length(self) -> float:
        """Half the outline's extent along the part's x axis, m: the characteristic length
        that turns θ into a C-space length (the spindle's half-length)."""
        xs = [p[0] for p in self.points]
        return 0.5 * (max(xs) - min(xs))

    @property
    def half_width(self) -> float:
        """Half the outline's extent along the part's y axis, m (the spindle's radius)."""
        ys = [p[1] for p in self.points]
        return 0.5 * (max(ys) - min(ys))

    @property
    def stroke(self) -> float:
        """The compliant element's stroke, m (0 for a rigid part)."""
        return self.compliance.stroke if self.compliance else 0.0


@dataclass(frozen=True)
class Piece:
    """A convex block of a fixture (one collision box or prism): name and counter-clockwise
    corners in the task plane, m."""

    name: str
    points: tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class Fixture:
    """A fixed body in the task plane, standing on a load cell or not.

    Attributes
    ----------
    name
        Its name (``left``, ``right``: the support's side in the spindle task).
    vertices
        Counter-clockwise outline.
    edges
        One per side of the outline, in outline order (``edges[k]`` joins vertices k and
        k + 1, in the direction its ``start`` and ``end`` say).
    pieces
        Convex blocks whose union is the outline.
    height
        Extrusion height above the table, m.
    mass
        kg.
    load_cell
        Whether a force sensor sits under it.
    material
        Contact properties.
    """

    name: str
    vertices: tuple[Vertex, ...]
    edges: tuple[Edge, ...]
    pieces: tuple[Piece, ...]
    height: float
    mass: float
    load_cell: bool
    material: Material

    @property
    def points(self) -> tuple[tuple[float, float], ...]:
        """Vertex positions in the task plane, m."""
        return tuple(v.xy for v in self.vertices)

    @property
    def convex_vertices(self) -> tuple[int, ...]:
        """Indices of the outline's convex vertices (those that can touch a part edge; a
        concave or straight vertex takes no vertex contact)."""
        return tuple(i for i, turn in enumerate(turns(self.points)) if turn > 0)


@dataclass(frozen=True)
class Workspace:
    """Where the task sits.

    Attributes
    ----------
    origin, yaw
        The task frame's origin (m) and yaw (rad) in the world's horizontal plane.
    plane_height
        z of the task plane in world, m.
    robot
        The robot model's name (``scorbot_er7``).
    robot_base_xy, robot_base_yaw
        The robot base in world, on the table (m, rad).
    """

    origin: tuple[float, float]
    yaw: float
    plane_height: float
    robot: str
    robot_base_xy: tuple[float, float]
    robot_base_yaw: float


@dataclass(frozen=True)
class Grasp:
    """How the part is held: the tool point at ``point`` of the part frame (m), the tool's
    y axis along the part's x axis turned by ``yaw`` (rad), the gripper pointing down, the
    fingers ``finger_gap`` (m) apart."""

    point: tuple[float, float]
    yaw: float
    finger_gap: float


@dataclass(frozen=True)
class Goal:
    """The goal pose (x m, y m, θ rad, δ m) and how far from it still counts: position
    (m), angle (rad), compression (m, ``None`` for a rigid part)."""

    pose: tuple[float, float, float, float]
    position_tolerance: float
    angle_tolerance: float
    compression_tolerance: float | None


@dataclass(frozen=True)
class Region:
    """Where the part may be in a contact formation: the task region.

    The formation enumeration keeps only poses whose part frame origin lies in ``x`` ×
    ``y`` and whose yaw lies in ``yaw``; the sampling draws the yaw from ``yaw``.

    Attributes
    ----------
    x, y
        Bounds of the part frame's origin in the task frame, m, ``(low, high)``; an
        unbounded side is ``-inf`` or ``inf``.
    yaw
        Bounds of the part's yaw, rad, ``(low, high)``, finite, at most 2π apart (poses are
        not wrapped: the range is one interval around the task's working orientation).
    """

    x: tuple[float, float]
    y: tuple[float, float]
    yaw: tuple[float, float]

    def contains(self, pose: tuple[float, ...]) -> bool:
        """Whether ``pose`` (x m, y m, θ rad, ...) lies in the region (bounds included)."""
        x, y, theta = (float(v) for v in pose[:3])
        return (
            self.x[0] <= x <= self.x[1]
            and self.y[0] <= y <= self.y[1]
            and self.yaw[0] <= theta <= self.yaw[1]
        )


@dataclass(frozen=True)
class Sensors:
    """Zero-mean Gaussian sensor noise: pose (x m, y m, θ rad, δ m), each fixture's force
    (N), sampled every ``period`` (s)."""

    pose_std: tuple[float, float, float, float]
    force_std: float
    period: float


@dataclass(frozen=True)
class MonitorTuning:
    """How the task's geometric Process Monitor weighs its evidence, where the task needs
    other than the defaults (:class:`~hds_pbd.contact.monitors.GeometricMonitorConfig`).

    Attributes
    ----------
    squeeze
        :attr:`~hds_pbd.contact.monitors.GeometricMonitorConfig.squeeze`: the cost of
        explaining a load cell's force by a wedge between opposing contacts, 1 (0: none).
    """

    squeeze: float = 0.0


@dataclass(frozen=True)
class AssemblyTask:
    """A planar assembly task as its task model file describes it.

    Attributes
    ----------
    name, description
        What it is.
    part
        The moving part.
    fixtures
        The fixed bodies, in file order.
    workspace, grasp
        Where the task sits and how the part is held.
    start
        The start pose (x m, y m, θ rad, δ m).
    goal
        The goal.
    sensors
        Sensor noise.
    region
        Where the part may be in a contact formation.
    source
        The file it was read from.
    monitor
        The geometric monitor's tuning for this task.
    """

    name: str
    description: str
    part: Part
    fixtures: tuple[Fixture, ...]
    workspace: Workspace
    grasp: Grasp
    start: tuple[float, float, float, float]
    goal: Goal
    sensors: Sensors
    region: Region
    source: str
    monitor: MonitorTuning = MonitorTuning()

    @property
    def friction(self) -> float:
        """The smallest friction coefficient of part and fixtures, 1."""
        return min(self.part.material.friction, *(f.material.friction for f in self.fixtures))
