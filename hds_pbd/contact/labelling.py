"""Ground-truth labelling: the formation in force, from privileged simulator data.

For training and scoring only: the Process Monitor never sees these. The truth is the set
of primitives whose signed distance, at the simulator's true pose, shows contact: at most a
small gap, and down to a few millimetres of overlap (the compliant hydroelastic spindle
sinks in by about 1.5 mm under 10 N), restricted to the load cells that actually carry
contact force in the simulator's contact results: a primitive on a fixture that stands on
a load cell counts only while that load cell is loaded. A primitive on a fixture without a
load cell counts by the pose alone (nothing senses its force, so nothing gates it).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from hds_pbd.contact.formations import (
    NO_CONTACT_ID,
    FormationCatalogue,
    load_spindle_catalogue,
)
from hds_pbd.contact.geometry import TaskGeometry, spindle_task_model
from hds_pbd.errors import InputError

#: How far beyond its edge's ends (as a fraction of the edge) a contact point still counts
#: as on the edge.
EDGE_MARGIN = 0.02


class FormationLabeller:
    """Formation ids from true poses (and which supports carry force).

    Parameters
    ----------
    catalogue
        The task's formations (default: the shipped spindle catalogue).
    geometry
        The task geometry.
    gap
        Largest signed distance that still counts as contact, m.
    overlap
        Deepest overlap that counts as contact (deeper: a point on the far side), m.
    """

    def __init__(
        self,
        catalogue: FormationCatalogue | None = None,
        geometry: TaskGeometry | None = None,
        gap: float = 1e-4,
        overlap: float = 3e-3,
    ) -> None:
        self.geometry = geometry or TaskGeometry()
        if catalogue is None and self.geometry.task.name != spindle_task_model().name:
            raise InputError(
                "the labeller of a task other than the bundled spindle needs its formation "
                "catalogue (catalogue=, e.g. from a task directory's formations.json)",
                field="catalogue",
                value=self.geometry.task.name,
            )
        self.catalogue = catalogue or load_spindle_catalogue()
        g = self.geometry
        self._cells = frozenset(g.load_cells)
        self._names = frozenset(g.fixtures)
        # Per primitive, its load cell's name, or None (counted by pose alone).
        self._cell_of = [p.load_cell for p in g.primitives]
        self._all_sensed = all(c is not None for c in self._cell_of)
        self.gap = float(gap)
        self.overlap = float(overlap)
        self._sets = []
        for f in self.catalogue.formations:
            for m in f.members or (f.primitives,):
                self._sets.append((frozenset(m), f.id))

    def _loaded(self, loaded_sides: Iterable[str] | None) -> frozenset[str] | None:
        if loaded_sides is None:
            return None
        loaded = frozenset(loaded_sides)
        if not loaded <= self._names:
            unknown = sorted(loaded - self._names)[0]
            raise ValueError(
                f"loaded load cell {unknown!r}: not a fixture of the {self.geometry.task.name} "
                f"task (its load cells: {', '.join(self.geometry.load_cells) or 'none'})"
            )
        return loaded

    def primitives(
        self, pose: np.ndarray, loaded_sides: Iterable[str] | None = None
    ) -> frozenset[str]:
        """The active primitives at ``pose``.

        Parameters
        ----------
        pose
            True pose (x m, y m, θ rad, δ m), shape (4,).
        loaded_sides
            The names of the load-cell fixtures that carry load
            (:attr:`~hds_pbd.contact.geometry.TaskGeometry.load_cells`; the spindle's
            ``left``, ``right``): a primitive on a load-cell fixture not named is left
            out; one on a fixture without a load cell is kept by its pose alone (naming
            such a fixture changes nothing). ``None``: every load cell counts as loaded.

        Raises
        ------
        ValueError
            For a name that is no fixture of the task.
        """
        g = self.geometry
        d, s, _ = g.distances_one(np.asarray(pose, dtype=float))
        on_edge = (s >= -EDGE_MARGIN) & (s <= 1.0 + EDGE_MARGIN)
        active = (d <= self.gap) & (d >= -self.overlap) & on_edge
        loaded = self._loaded(loaded_sides)
        cell_of = self._cell_of
        return frozenset(
            g.primitives[i].label
            for i in np.flatnonzero(active)
            if loaded is None or cell_of[i] is None or cell_of[i] in loaded
        )

    def label(self, pose: np.ndarray, loaded_sides: Iterable[str] | None = None) -> str:
        """The formation id in force at ``pose`` with these load cells loaded (as
        :meth:`primitives`).

        Where the active set is not a catalogued formation (a near-degenerate pose), the
        catalogued formation sharing the most primitives with it, and then the one with
        fewest extra primitives, is taken.
        """
        loaded = self._loaded(loaded_sides)
        if loaded is not None and self._all_sensed and not loaded & self._cells:
            return NO_CONTACT_ID
        prims = self.primitives(pose, loaded_sides)
        if not prims:
            return NO_CONTACT_ID
        exact = self.catalogue.lookup(prims)
        if exact is not None:
            return exact
        best = max(self._sets, key=lambda item: (len(item[0] & prims), -len(item[0] - prims)))
        return best[1] if best[0] & prims else NO_CONTACT_ID

    def labels(self, poses: np.ndarray, loaded: np.ndarray | None = None) -> list[str]:
        """Labels of many poses.

        Parameters
        ----------
        poses
            True poses (x m, y m, θ rad, δ m), shape (n, 4).
        loaded
            Whether each load cell carries load, in the geometry's order
            (:attr:`~hds_pbd.contact.geometry.TaskGeometry.load_cells`; the spindle's:
            left, right), bool, shape (n, n_load_cells); ``None``: all loaded.
        """
        poses = np.asarray(poses, dtype=float)
        cells = self.geometry.load_cells
        if loaded is not None:
            loaded = np.asarray(loaded, dtype=bool)
            if loaded.shape != (len(poses), len(cells)):
                raise ValueError(
                    f"loaded: shape {loaded.shape}, expected ({len(poses)}, {len(cells)}) "
                    f"(one column per load cell: {', '.join(cells) or 'none'})"
                )
        out = []
        for k, pose in enumerate(poses):
            sides = None
            if loaded is not None:
                sides = [cell for cell, on in zip(cells, loaded[k].tolist()) if on]
            out.append(self.label(pose, sides))
        return out
