"""Process Monitor algorithms: which contact formation the sensed signals show.

The geometric monitor follows seed 000: the sensed pose narrows the choice to the few
formations whose primitives are all near contact, and the sensed load-cell forces pick one:
a formation predicts, for each load cell (each fixture that stands on one, in the task
model's order: :attr:`TaskGeometry.load_cells`), a force inside the friction cones of its
primitives there (and none on a load cell it does not touch). A contact on a fixture
without a load cell predicts no force anywhere: it is judged by the pose alone. Each
candidate's score adds its position misfit and the force misfit. The position misfit
judges each primitive alone, in distance standard deviations: the formation's primitives
should be in contact (or sunk in a little), and the nearby primitives it leaves out should
be apart. The pose is low-passed first (``filter_tau``), which shrinks its noise by about
``sqrt(dt / 2 tau)``.
A new formation is accepted by a cumulative-sum test: its score advantage over the current
formation, summed over samples (each capped, negative ones too), must reach ``threshold``
(twice that when it is not a neighbour of the current formation), so that strong evidence
switches in a few samples, weak evidence in more, and noise does not chatter.

Per sample the scores are computed for all feasible formations at once; what depends only
on which primitives are candidates (the feasible member sets, their primitives, load cells
and Occam rows) is built the first time a set of candidates is seen and kept.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hds_pbd.contact.formations import (
    NO_CONTACT_ID,
    FormationCatalogue,
    load_spindle_catalogue,
)
from hds_pbd.contact.geometry import TaskGeometry, spindle_task_model
from hds_pbd.contact.monitor_api import (
    DEFAULT_MONITOR,
    MONITOR_KINDS,
    ContactMonitor,
    MonitorState,
)
from hds_pbd.contact.noise import NoiseModel
from hds_pbd.errors import InputError


@dataclass(frozen=True)
class GeometricMonitorConfig:
    """Tuning of the geometric monitor.

    Attributes
    ----------
    position_sigmas
        A primitive is a candidate while its signed distance is within this many position
        standard deviations of contact.
    min_force, min_force_sigmas
        Smallest load-cell force that counts as contact on that load cell: the lesser of
        ``min_force`` (N) and ``min_force_sigmas`` force standard deviations (a light
        contact is seen once it stands out of the noise).
    contact_tol
        Geometric contact tolerance added to the noise, m.
    contact_gap
        The distance below which a primitive is taken as touching, m (as the ground
        truth's labeller).
    exclusion_cap
        Most the left-out primitives that seem to overlap can cost together (they are
        often one contact seen by several primitives, and position noise has heavier
        tails than the force evidence).
    max_overlap
        How deep a compliant contact may sink in and still be a candidate, m (and cost
        nothing in position).
    filter_tau
        Time constant of the low-pass filter on the sensed pose, s (0: none).
    sample_period
        The sensor period the noise figures refer to, s. Evidence accumulates per sample
        (each sample's noise is independent), so a decimated recording decides more
        slowly in time.
    margin
        A challenger must score this much better than the current formation to count.
    threshold
        Evidence (summed score advantage) at which a challenger is accepted.
    evidence_cap
        Most evidence one sample can add (so that one noise spike cannot switch).
    occam
        Score added per primitive whose cone is apart from its load cell's other contacts
        and that the measured force does not need.
    squeeze
        How much a formation that explains a load cell's force only by squeezing the
        fixture between opposing contacts (a wedge: two of its force directions there more
        than 90° plus two friction cones apart, at its witness pose) pays for it: this
        times the force misfit of its best single contact there (0: a wedge explains
        every force in its cones' hull at no cost). A wedge needs normal forces of about
        the net force over µ: a rigid part held in a hole with play, pushed on its
        bottom, is read as sitting on the bottom rather than wedged across the walls
        (where the sensed pose, off by the fixtures' placement, cannot tell them apart).
    """

    position_sigmas: float = 4.0
    min_force: float = 0.8
    min_force_sigmas: float = math.inf
    contact_tol: float = 6e-4
    occam: float = 0.5
    contact_gap: float = 1e-4
    max_overlap: float = 2.5e-3
    exclusion_cap: float = 3.0
    filter_tau: float = 0.01
    sample_period: float = 0.001
    margin: float = 0.0
    threshold: float = 20.0
    evidence_cap: float = 12.0
    squeeze: float = 0.0


@dataclass(frozen=True, eq=False)
class _MemberTables:
    """The monitor's tables of member sets that :class:`_Feasible` selects from (built once
    by :class:`GeometricMonitor`; read-only)."""

    ids: list[str]
    """Each member set's formation id."""
    maskf: np.ndarray
    """Which primitives each member set holds, 0/1, shape (members, primitives)."""
    side_has: np.ndarray
    """Whether each member set touches each load cell's fixture, shape (members, cells)."""
    side_angles: np.ndarray
    """Per member set and load cell, its rows of ``relative``, shape (members, cells,
    width)."""
    occam_member: np.ndarray
    """Each Occam row's member set, shape (r,)."""
    occam_partners: np.ndarray
    """Each Occam row's partner rows of ``relative``, shape (r, width)."""
    relative: np.ndarray
    """Force directions relative to their load cell's force, as linear maps of the sample's
    angles, shape (rows, angles)."""
    occam_gaps: np.ndarray
    """Per Occam row, the angle to each partner, as linear maps, shape (width, r, angles)."""
    occam: float
    """The config's weight of an Occam row."""


class _Feasible:
    """The member sets feasible for one set of candidate primitives, and their arrays.

    Built once per set of candidate primitives (the set changes every few samples). The
    force test works on the angles of the used angle-table rows relative to each load
    cell's force, and on their negatives: the minimum of both over a group of rows
    gives the group's ``lo`` and ``-hi`` at once.

    Attributes
    ----------
    members
        Indices of the feasible member sets, shape (m,).
    ids
        Their formations' ids.
    at
        Formation id -> its position in ``members`` (an int), or positions (an array)
        when several of its member sets are feasible.
    near
        The candidate primitives, shape (n,).
    mask, left_out
        Which of them each member set includes, and which it leaves out, shape (m, n),
        0/1.
    has, lacks
        Whether each member set touches each load cell's fixture, and whether not, shape
        (m, cells).
    angles
        Rows of the used force directions relative to their load cell's force, plus π, as
        a linear map of the sample's angles ``(1, the part edges' normals, each load
        cell's force)``, shape (u, angles); ``None`` when no member set has a primitive on
        a load cell's fixture (then ``groups`` and the Occam rows are ``None`` too).
    groups
        Per member set and load cell, then per Occam row (the other primitives on its
        load cell): its relative angles and their negatives, as indices into the
        flattened (2, u) signed angles, padded by repeating one, shape
        (width, 2, cells m + r).
    gaps
        Per Occam row (a primitive on a load cell with two or more): the angle between its
        force direction and each partner's, plus π, as a linear map of the sample's
        angles, shape (width r, angles) (partner-major, padded by repeating one).
    occam_owner
        Occam rows per member set, shape (m, r), 0/1 times the config's ``occam``;
        ``None`` when there are none.
    m2
        ``cells m``: the groups of the member sets (before the Occam rows').
    no_position
        With no candidates, the position misfit of each member set (zeros, shape (m,));
        otherwise ``None``.
    twice, signs
        Indices that repeat the u used rows twice, and 1.0 then -1.0 for each, shape (2 u,)
        (the signed angles of ``groups``, flattened).
    per_side
        Per member set and load cell, the index of each of the three per-cell force
        terms in their (3, cells) array, shape (3, m, cells).
    """

    __slots__ = (
        "members",
        "ids",
        "at",
        "near",
        "mask",
        "left_out",
        "has",
        "angles",
        "groups",
        "gaps",
        "occam_owner",
        "m2",
        "no_position",
        "twice",
        "signs",
        "per_side",
        "lacks",
    )

    def __init__(self, tables: _MemberTables, candidate: np.ndarray) -> None:
        members = np.flatnonzero(tables.maskf.dot(~candidate) == 0)
        self.members = members
        member_list = members.tolist()
        all_ids = tables.ids
        self.ids = [all_ids[k] for k in member_list]
        where: dict[str, list[int]] = {}
        for pos, fid in enumerate(self.ids):
            where.setdefault(fid, []).append(pos)
        self.at = {fid: (p[0] if len(p) == 1 else np.array(p)) for fid, p in where.items()}
        near = self.near = np.flatnonzero(candidate)
        n_cells = tables.side_has.shape[1]
        self.m2 = n_cells * len(members)
        self.no_position = None if len(near) else np.zeros(len(members))
        self.mask = np.ascontiguousarray(tables.maskf.take(members, 0).take(near, 1))
        self.left_out = 1.0 - self.mask
        self.has = tables.side_has[members]
        self.lacks = ~self.has
        self.angles = self.groups = self.gaps = self.occam_owner = None
        self.twice = self.signs = self.per_side = None
        if not self.has.any():
            return
        sides = tables.side_angles[members]
        groups = [sides.reshape(-1, sides.shape[-1])]
        chosen = np.zeros(len(all_ids), dtype=bool)
        chosen[members] = True
        rows = np.flatnonzero(chosen[tables.occam_member])
        if len(rows):
            position = np.full(len(all_ids), -1)
            position[members] = np.arange(len(members))
            owner = np.zeros((len(members), len(rows)))
            owner[position[tables.occam_member[rows]], np.arange(len(rows))] = 1.0
            self.occam_owner = tables.occam * owner
            groups.append(tables.occam_partners[rows])
        flat = np.concatenate(groups)
        # The rows used, in order, and each one's place among them.
        is_used = np.zeros(len(tables.relative), dtype=bool)
        is_used[flat] = True
        used = np.flatnonzero(is_used)
        place = np.zeros(len(tables.relative), dtype=used.dtype)
        place[used] = np.arange(len(used))
        self.angles = tables.relative[used]
        self.twice = np.concatenate([np.arange(len(used))] * 2)
        self.signs = np.repeat([1.0, -1.0], len(used))
        per = np.arange(3 * n_cells).reshape(3, 1, n_cells)
        self.per_side = np.broadcast_to(per, (3, len(members), n_cells)).copy()
        local = place[flat].T  # (width, groups)
        self.groups = np.ascontiguousarray(np.stack([local, local + len(used)], 1))
        if len(rows):
            self.gaps = np.ascontiguousarray(
                tables.occam_gaps[:, rows].reshape(-1, tables.occam_gaps.shape[-1])
            )


class GeometricMonitor:
    """The geometric Process Monitor (a :class:`~hds_pbd.contact.monitor_api.ContactMonitor`).

    Works on any task: built from its geometry and its formation catalogue (for a built
    task directory, :func:`hds_pbd.contact.task_contact.load_task_contact`), it reads the
    sensed pose and the forces of the geometry's load cells
    (:attr:`~hds_pbd.contact.geometry.TaskGeometry.load_cells`, in that order).

    Parameters
    ----------
    catalogue
        The task's contact formations (default: the shipped spindle catalogue, for the
        spindle's geometry only).
    noise
        Expected sensor noise.
    config
        Tuning (default :class:`GeometricMonitorConfig` with the task model's
        ``monitor`` section).
    geometry
        The task geometry (default: the spindle's).

    Raises
    ------
    InputError
        When another task's geometry comes without its catalogue, or a catalogue names a
        primitive the geometry does not have (a catalogue of another task).
    """

    name = "geometric"

    #: How many sets of candidate primitives the monitor keeps the feasible member sets
    #: of (a recorded insertion shows a few hundred).
    feasible_cache_size = 4096

    def __init__(
        self,
        catalogue: FormationCatalogue | None = None,
        noise: NoiseModel | None = None,
        config: GeometricMonitorConfig | None = None,
        geometry: TaskGeometry | None = None,
    ) -> None:
        self.geometry = geometry or TaskGeometry()
        g = self.geometry
        if catalogue is None and g.task.name != spindle_task_model().name:
            raise InputError(
                "the geometric monitor of a task other than the bundled spindle needs its "
                "formation catalogue (catalogue=, e.g. from a task directory's formations.json)",
                field="catalogue",
                value=g.task.name,
            )
        self.catalogue = catalogue or load_spindle_catalogue()
        self.noise = noise or NoiseModel()
        self.config = config or GeometricMonitorConfig(squeeze=g.task.monitor.squeeze)
        sx, sy, sth, sde = self.noise.pose_std
        lever = g.half_length
        # One distance sigma for every primitive: position, lever arm of θ, compression.
        self._sigma_raw = math.sqrt(sx**2 + sy**2 + (lever * sth) ** 2 + sde**2)
        self._sigma_f = max(self.noise.force_std, 0.05)
        self._min_force = min(self.config.min_force, self.config.min_force_sigmas * self._sigma_f)
        ids, members = [], []
        for f in self.catalogue.formations:
            for m in f.members or (f.primitives,):
                unknown = [label for label in m if label not in g.index]
                if unknown:
                    raise InputError(
                        f"formation {f.id} ({f.label}): primitive {unknown[0]!r} is not one "
                        f"of the {g.task.name} task's (a catalogue of another task?)",
                        field="catalogue",
                        value="+".join(m),
                    )
                ids.append(f.id)
                members.append([g.index[label] for label in m])
        self._ids = ids
        n_prim = len(g.primitives)
        mask = np.zeros((len(ids), n_prim), dtype=bool)
        for k, rows in enumerate(members):
            mask[k, rows] = True
        self._maskf = mask.astype(float)
        # Each primitive's load cell (-1: a fixture without one, sensed by pose alone).
        cell = g.primitive_cells.tolist()
        n_cells = len(g.load_cells)
        n_part_edges = len(g.part_edges)
        self._n_cells = n_cells
        self._n_forces = 2 * n_cells
        self._neighbours = {f.id: set() for f in self.catalogue.formations}
        for a, b in self.catalogue.events:
            self._neighbours[a].add(b)
        self._half_cone = math.atan(g.friction)
        # The direction of the force a contact puts on its fixture, as a row of an angle
        # table: a VE contact's is fixed (into the fixture edge), rows 0..n_prim-1; an EV
        # contact's follows the part edge's outward normal, row n_prim + edge, set per
        # sample.
        self._phi_ve = np.array(
            [
                math.atan2(-g.edges[p.edge].normal[1], -g.edges[p.edge].normal[0])
                if p.kind == "VE"
                else 0.0
                for p in g.primitives
            ]
        )
        n_rows = n_prim + n_part_edges
        row = [i if p.kind == "VE" else n_prim + p.edge for i, p in enumerate(g.primitives)]
        width = max(1, max(len(r) for r in members))
        # Per member set and load cell: its primitives' rows as indices into the flattened
        # (n_cells, n_rows) relative angles, padded by repeating the first (a repeat
        # changes no minimum or maximum); per primitive on a load cell with two or more
        # (Occam), its index and its partners'.
        self._side_angles = np.zeros((len(members), n_cells, width), dtype=int)
        self._side_has = np.zeros((len(members), n_cells), dtype=bool)
        occam_member, occam_angle, occam_partners = [], [], []
        for k, rows in enumerate(members):
            for side in range(n_cells):
                sel = [side * n_rows + row[r] for r in rows if cell[r] == side]
                if not sel:
                    continue
                self._side_has[k, side] = True
                self._side_angles[k, side] = sel + [sel[0]] * (width - len(sel))
                for i in range(len(sel) if len(sel) >= 2 else 0):
                    others = sel[:i] + sel[i + 1 :]
                    occam_member.append(k)
                    occam_angle.append(sel[i])
                    occam_partners.append(others + [others[0]] * (width - len(others)))
        self._wedges = self._wedge_rows(members, cell, row, n_rows) if self.config.squeeze else {}
        self._wedge_at: dict[bytes, tuple] = {}
        self._occam_member = np.array(occam_member, dtype=int)
        self._occam_angle = np.array(occam_angle, dtype=int)
        self._occam_partners = np.array(occam_partners, dtype=int).reshape(-1, width)
        # Each (load cell, row) pair's force direction relative to the cell's force, plus
        # π, as a linear map of (1, the part edges' normal angles, each cell's force angle).
        self._relative = np.zeros((n_cells * n_rows, 1 + n_part_edges + n_cells))
        for side in range(n_cells):
            at = side * n_rows
            self._relative[at : at + n_prim, 0] = self._phi_ve + np.pi
            self._relative[at + n_prim : at + n_rows, 0] = np.pi
            self._relative[at + n_prim : at + n_rows, 1 : 1 + n_part_edges] = np.eye(n_part_edges)
            self._relative[at : at + n_rows, 1 + n_part_edges + side] = -1.0
        # Per Occam row and partner: the angle between their force directions, plus π, as
        # a linear map of the sample's angles, shape (width, rows, 7).
        partners = self._relative[self._occam_partners.T]
        self._occam_gaps = self._relative[self._occam_angle] - partners
        self._occam_gaps[..., 0] += np.pi
        # Per-sample constants as 0-d arrays (the same numbers as the Python floats, which a
        # ufunc would convert at every call).
        self._inv_var = 1.0 / self._sigma_f**2
        self._inv_var2 = np.full(n_cells, self._inv_var)
        self._zero = np.array(0.0)
        self._two_pi = np.array(2 * np.pi)
        self._pi = np.array(np.pi)
        self._half_pi = np.array(np.pi / 2)
        self._half_cone_0d = np.array(self._half_cone)
        self._two_half_cones = np.array(2 * self._half_cone)
        self._exclusion_cap = np.array(self.config.exclusion_cap)
        # Kept results of functions of their keys alone (no state: answers do not depend
        # on what they hold): feasible member sets per set of candidates, candidate
        # bounds per distance sigma.
        self._feasible: dict[bytes, _Feasible] = {}
        self._tables = _MemberTables(
            ids=self._ids,
            maskf=self._maskf,
            side_has=self._side_has,
            side_angles=self._side_angles,
            occam_member=self._occam_member,
            occam_partners=self._occam_partners,
            relative=self._relative,
            occam_gaps=self._occam_gaps,
            occam=self.config.occam,
        )
        self._bounds: dict[float, tuple[np.ndarray, ...]] = {}
        self._sigma_at: dict[float, float] = {}

    def _wedge_rows(
        self, members: list[list[int]], cell: list[int], row: list[int], n_rows: int
    ) -> dict[int, list[tuple[int, np.ndarray]]]:
        """Per member set that wedges a load cell's fixture (:attr:`GeometricMonitorConfig
        .squeeze`): (load cell, its primitives' rows of the relative-angle table)."""
        g = self.geometry
        apart = math.pi / 2 + 2 * self._half_cone
        out: dict[int, list[tuple[int, np.ndarray]]] = {}
        for k, rows in enumerate(members):
            q = np.asarray(self.catalogue.by_id(self._ids[k]).witness, float)
            for side in range(len(g.load_cells)):
                on = [r for r in rows if cell[r] == side]
                if len(on) < 2:
                    continue
                dirs = [g.force_directions(q, g.primitives[r].label)[0] for r in on]
                widest = max(
                    math.acos(max(-1.0, min(1.0, float(a @ b))))
                    for i, a in enumerate(dirs)
                    for b in dirs[i + 1 :]
                )
                if widest > apart:
                    at = np.array([side * n_rows + row[r] for r in on], dtype=int)
                    out.setdefault(k, []).append((side, at))
        return out

    def _squeezed(self, feasible: _Feasible, angles: np.ndarray, mags: list[float]) -> Any:
        """The squeeze misfit of each feasible member set (see
        :attr:`GeometricMonitorConfig.squeeze`), shape (m,), or ``None`` when none wedges."""
        key = feasible.members.tobytes()
        found = self._wedge_at.get(key)
        if found is None:  # a pure function of the key: kept, not state
            found = tuple(
                (pos, side, rows)
                for pos, k in enumerate(feasible.members.tolist())
                for side, rows in self._wedges.get(k, ())
            )
            self._wedge_at[key] = found
        if not found:
            return None
        extra = np.zeros(len(feasible.members))
        weight = self.config.squeeze * self._inv_var
        for pos, side, rows in found:
            off = (self._relative[rows] @ angles) % (2 * math.pi) - math.pi
            excess = min(max(float(np.abs(off).min()) - self._half_cone, 0.0), math.pi / 2)
            extra[pos] += weight * (mags[side] * math.sin(excess)) ** 2
        return extra

    def initial_state(self) -> MonitorState:
        """Start in the task's start formation (no contact)."""
        return MonitorState(current=NO_CONTACT_ID)

    def _sigma_for(self, dt: float) -> float:
        """Distance sigma of the filtered pose at sample spacing ``dt`` (s), m."""
        tau = self.config.filter_tau
        raw = self._sigma_raw
        if tau > 0:  # an exponential filter's variance factor a / (2 - a)
            a = 1.0 - math.exp(-dt / tau)
            raw *= math.sqrt(a / (2.0 - a))
        return raw + 1e-4

    def _bounds_for(self, sig: float) -> tuple[np.ndarray, ...]:
        """Open bounds on (distance, s) of a candidate primitive at distance sigma ``sig``
        (shape (2, n_primitives)), then, as 0-d arrays, ``sig``, ``2 contact_gap / sig``
        and ``-max_overlap / sig`` (the scale and kinks of the position misfit of each
        primitive alone)."""
        found = self._bounds.get(sig)
        if found is None:
            cfg = self.config
            # Near contact, with the contact point near the edge. Compliant contact sinks
            # in: up to max_overlap below zero is still contact.
            reach = cfg.position_sigmas * sig + cfg.contact_tol
            n_prim = len(self.geometry.primitives)
            found = (  # the bounds for every primitive (no broadcasting per sample)
                np.repeat(np.array([[-(reach + cfg.max_overlap)], [-reach / 0.1]]), n_prim, 1),
                np.repeat(np.array([[reach], [1.0 + reach / 0.1]]), n_prim, 1),
                np.array(sig),
                np.array(2.0 * cfg.contact_gap / sig),
                np.array(-cfg.max_overlap / sig),
            )
            if len(self._bounds) >= 64:
                self._bounds.clear()
            self._bounds[sig] = found
        return found

    def _feasible_for(self, candidate: np.ndarray) -> _Feasible:
        """The feasible member sets for these candidate primitives (kept for reuse)."""
        key = candidate.tobytes()
        found = self._feasible.get(key)
        if found is None:
            if len(self._feasible) >= self.feasible_cache_size:
                self._feasible.clear()
            found = self._feasible[key] = _Feasible(self._tables, candidate)
        return found

    def _evaluate(
        self, pose: Sequence[float], forces: Any, dt: float
    ) -> tuple[_Feasible, np.ndarray]:
        """The position-feasible member sets and their scores, at sample spacing ``dt`` (s)."""
        sig = self._sigma_at.get(dt)
        if sig is None:
            if len(self._sigma_at) >= 64:
                self._sigma_at.clear()
            sig = self._sigma_at[dt] = self._sigma_for(dt)
        ds, normal_angles = self.geometry.distances_linear(pose)
        bounds = self._bounds.get(sig) or self._bounds_for(sig)
        near = (ds > bounds[0]) & (ds < bounds[1])
        candidate = near[0] & near[1]
        feasible = self._feasible.get(candidate.tobytes()) or self._feasible_for(candidate)
        # Position misfit of each primitive alone, in distance sigmas: a formation's
        # primitives should be in contact (distance 0, or sunk in by up to max_overlap); a
        # nearby primitive it leaves out should be apart: the two costs cross at
        # ``contact_gap``.
        if feasible.no_position is not None:  # no candidates: no misfit (zeros)
            pos = feasible.no_position
        else:
            zero = self._zero
            z = ds[0].take(feasible.near) / bounds[2]
            exc = np.maximum(bounds[3] - z, zero)
            exc *= exc
            zin = z - np.maximum(np.minimum(z, zero), bounds[4])
            zin *= zin
            pos = feasible.mask.dot(zin) + np.minimum(
                feasible.left_out.dot(exc), self._exclusion_cap
            )
        # (fx, fy) of each load cell in turn.
        f = np.asarray(forces, dtype=float).reshape(self._n_forces).tolist()
        fx, fy = f[0::2], f[1::2]
        mags = list(map(math.hypot, fx, fy))
        inv_var = self._inv_var
        if feasible.angles is None:  # no member set touches a load cell: all force is misfit
            total = 0.0
            for m in mags:
                total += m * m
            return feasible, pos + total * inv_var
        # Force misfit per load cell: inside the hull of the friction cones of the
        # formation's primitives there and at least min_force; none on an untouched one.
        angles = np.array([1.0, *normal_angles, *map(math.atan2, fy, fx)])
        off = feasible.angles.dot(angles) % self._two_pi - self._pi  # wrapped to [-π, π)
        # Per group, max(lo - h, -(hi + h)) (= max(lo, -hi) - h): how far the force is
        # outside the cones' hull.
        signed = off.take(feasible.twice) * feasible.signs  # off, then -off (as off * -1)
        lo_signed = signed.take(feasible.groups).min(0)  # (2, groups)
        outside = np.maximum(lo_signed[0], lo_signed[1]) - self._half_cone_0d
        m2 = feasible.m2
        least = self._min_force
        short2, mag2 = [], []
        for m in mags:
            short = least - m
            if short < 0.0:  # as max(short, 0.0), NaN kept
                short = 0.0
            short2.append(short * short)
            mag2.append(m**2)
        per = np.array([mags, short2, mag2])
        excess = outside[:m2].reshape(-1, self._n_cells)
        excess = np.minimum(np.maximum(excess, self._zero), self._half_pi)
        mag, short2, mag2 = per.take(feasible.per_side)  # each row of per, (m, cells)
        dist = mag * np.sin(excess)
        dist *= dist
        dist += short2
        np.copyto(dist, mag2, where=feasible.lacks)  # as np.where(has, dist, mag2)
        score = pos + dist.dot(self._inv_var2)
        if self._wedges:
            squeezed = self._squeezed(feasible, angles, mags)
            if squeezed is not None:
                score = score + squeezed
        if feasible.gaps is None:
            return feasible, score
        # Occam: a primitive whose friction cone is apart from the others' on its load cell,
        # and without which the force is still explained, carries no load: not a contact.
        gap = np.abs(feasible.gaps.dot(angles) % self._two_pi - self._pi)
        apart = gap.reshape(-1, len(outside) - m2).min(0) > self._two_half_cones
        return feasible, score + feasible.occam_owner.dot((outside[m2:] <= self._zero) & apart)

    def _member_scores(
        self, pose: np.ndarray, forces: np.ndarray, dt: float | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Indices of the position-feasible member sets and their scores (vectorised), for
        a pose filtered at sample spacing ``dt`` (s; default ``sample_period``)."""
        pose = np.asarray(pose, dtype=float).reshape(4)
        dt = self.config.sample_period if dt is None else float(dt)
        feasible, score = self._evaluate(pose, forces, dt)
        return feasible.members, score

    def scores(self, pose: np.ndarray, forces: np.ndarray) -> dict[str, float]:
        """Score (lower is better) of every candidate formation at one sample, by id."""
        members, score = self._member_scores(pose, forces)
        out: dict[str, float] = {}
        for k, value in zip(members, score):
            fid = self._ids[k]
            if fid not in out or value < out[fid]:
                out[fid] = float(value)
        return out

    def best(self, pose: np.ndarray, forces: np.ndarray) -> str | None:
        """The best-scoring formation at one sample (``None`` if none is feasible)."""
        members, score = self._member_scores(pose, forces)
        if members.size == 0:
            return None
        return self._ids[int(members[int(np.argmin(score))])]

    def _advantage(self, s_current: float, s_other: float) -> float:
        """How much better ``s_other`` scores than ``s_current``, capped both ways."""
        cap = self.config.evidence_cap
        if math.isinf(s_current) and math.isinf(s_other):
            return 0.0
        gain = s_current - s_other
        if gain > cap:
            return cap
        if gain < -cap:
            return -cap
        return gain  # NaN stays NaN

    def step(
        self, state: MonitorState, t: float, pose: np.ndarray, forces: np.ndarray
    ) -> MonitorState:
        """One sample; see :class:`~hds_pbd.contact.monitor_api.ContactMonitor`.

        A cumulative-sum test: each sample adds the candidate's score advantage over the
        current formation (capped at ``evidence_cap``, negative when the current one
        scores better) to the candidate's evidence, floored at zero; the candidate is
        accepted when its evidence reaches ``threshold`` (twice that when it is not a
        neighbour of the current formation). With no evidence left, the best challenger
        of the sample becomes the candidate.
        """
        cfg = self.config
        q = np.asarray(pose, dtype=float).reshape(4).tolist()
        tau = cfg.filter_tau
        last_t = state.last_t
        if state.filtered and tau > 0 and t > last_t:
            a = 1.0 - math.exp(-(t - last_t) / tau)
            q = [old + a * (new - old) for new, old in zip(q, state.filtered)]
        filtered = tuple(q)
        dt = t - last_t if t > last_t else cfg.sample_period  # NaN compares False
        feasible, score = self._evaluate(filtered, forces, dt)
        values = score.tolist()
        at = feasible.at

        def score_of(fid: str) -> float:
            pos = at.get(fid)
            if pos is None:
                return math.inf
            return values[pos] if isinstance(pos, int) else float(score[pos].min())

        s_current = score_of(state.current)
        if values:
            total = sum(values)
            # As numpy's argmin: the first minimum, or the first NaN.
            k = values.index(min(values)) if total == total else int(np.argmin(score))
            s_best = values[k]
        else:
            k, s_best = -1, math.inf
        candidate, evidence = state.candidate, state.evidence
        if candidate:
            s_candidate = score_of(candidate)
            if math.isinf(s_candidate) or s_candidate - s_best > cfg.evidence_cap:
                evidence = 0.0  # the candidate is no longer possible, or clearly beaten
            else:
                gain = self._advantage(s_current, s_candidate)
                evidence = max(0.0, evidence + gain)
        if evidence <= 0.0:
            candidate, evidence = "", 0.0
            if values:
                best = feasible.ids[k]
                gain = self._advantage(s_current, s_best)
                if best != state.current and gain > cfg.margin:
                    candidate, evidence = best, gain
        needed = cfg.threshold
        if candidate and candidate not in self._neighbours.get(state.current, ()):
            needed *= 2
        if candidate and evidence >= needed:
            return MonitorState(current=candidate, since=t, filtered=filtered, last_t=t)
        count = (
            state.count + 1 if candidate and candidate == state.candidate else int(bool(candidate))
        )
        return MonitorState(
            current=state.current,
            candidate=candidate,
            count=count,
            since=state.since,
            filtered=filtered,
            last_t=t,
            evidence=evidence,
        )


def make_monitor(
    kind: str = DEFAULT_MONITOR, noise: Mapping[str, Any] | None = None, **options: Any
) -> ContactMonitor:
    """A Process Monitor by name: ``"geometric"`` (seed 000's interpretable method, the
    baseline) or ``"learned"`` (the multilayer perceptron of
    :func:`hds_pbd.contact.learned.load_learned_monitor`).

    Parameters
    ----------
    kind
        Which algorithm.
    noise
        ``{"pose_std": [x, y, theta, delta], "force_std": f}``; defaults to the task's
        sensor noise (0.5 mm, 0.5°, 0.2 mm, 0.2 N).
    options
        Passed to the monitor's constructor: for the geometric monitor of a task other than
        the spindle, its ``geometry`` and ``catalogue``
        (:func:`hds_pbd.contact.task_contact.load_task_contact`); for the learned monitor
        also the ``path`` of its weights, trained on that task (the default: the
        spindle's shipped ones; ``hds-pbd task train-monitor DIR`` trains a task's).
    """
    model = NoiseModel.from_dict(noise)
    if kind == "geometric":
        return GeometricMonitor(noise=model, **options)
    if kind == "learned":
        from hds_pbd.contact.learned import load_learned_monitor

        return load_learned_monitor(noise=model, **options)
    raise InputError(
        f"unknown monitor (choose {', '.join(MONITOR_KINDS[:-1])} or {MONITOR_KINDS[-1]})",
        field="--monitor",
        value=kind,
    )
