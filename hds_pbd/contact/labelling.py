"""Ground-truth labelling: the formation in force, from privileged simulator data.

For training and scoring only: the Process Monitor never sees these. The truth is the set
of primitives whose signed distance, at the simulator's true pose, shows contact: at most a
small gap, and down to a few millimetres of overlap (the compliant hydroelastic spindle
sinks in by about 1.5 mm under 10 N), restricted to the supports that actually carry
contact force in the simulator's contact results.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from hds_pbd.contact.formations import (
    NO_CONTACT_ID,
    FormationCatalogue,
    load_spindle_catalogue,
)
from hds_pbd.contact.geometry import TaskGeometry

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
        self.catalogue = catalogue or load_spindle_catalogue()
        self.geometry = geometry or TaskGeometry()
        self.gap = float(gap)
        self.overlap = float(overlap)
        self._sets = []
        for f in self.catalogue.formations:
            for m in f.members or (f.primitives,):
                self._sets.append((frozenset(m), f.id))

    def primitives(
        self, pose: np.ndarray, loaded_sides: Iterable[str] | None = None
    ) -> frozenset[str]:
        """The active primitives at ``pose`` (x, y, θ, δ), optionally only on loaded sides."""
        g = self.geometry
        d, s, _ = g.distances_one(np.asarray(pose, dtype=float))
        on_edge = (s >= -EDGE_MARGIN) & (s <= 1.0 + EDGE_MARGIN)
        active = (d <= self.gap) & (d >= -self.overlap) & on_edge
        sides = None if loaded_sides is None else set(loaded_sides)
        return frozenset(
            g.primitives[i].label
            for i in np.flatnonzero(active)
            if sides is None or g.primitives[i].side in sides
        )

    def label(self, pose: np.ndarray, loaded_sides: Iterable[str] | None = None) -> str:
        """The formation id in force at ``pose``.

        Where the active set is not a catalogued formation (a near-degenerate pose), the
        catalogued formation sharing the most primitives with it, and then the one with
        fewest extra primitives, is taken.
        """
        if loaded_sides is not None and not set(loaded_sides):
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
        """Labels of many poses, shape (n, 4); ``loaded`` (n, 2) bool: left, right loaded."""
        poses = np.asarray(poses, dtype=float)
        out = []
        for k, pose in enumerate(poses):
            sides = None
            if loaded is not None:
                sides = [side for side, on in zip(("left", "right"), loaded[k]) if on]
            out.append(self.label(pose, sides))
        return out
