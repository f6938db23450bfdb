"""A contact sheet: every contact formation drawn at a witness pose, for a person to check."""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from hds_pbd.contact.formations import FormationCatalogue
from hds_pbd.contact.geometry import TaskGeometry

WINDOW_MARGIN = 0.05
"""Space left round what a panel shows, as a fraction of its larger side."""

TITLE_WIDTH = 34
"""Characters of a panel title's line; a longer label is broken after a ``+``."""


def panel_title(fid: str, label: str, dof: int, width: int = TITLE_WIDTH) -> str:
    """``"<id>: <label> (dof <dof>)"``, on more lines (broken after a ``+``) when long."""
    lines = [f"{fid}: "]
    for k, part in enumerate(label.split("+")):
        piece = part if k == 0 else "+" + part
        if len(lines[-1]) + len(piece) > width and lines[-1].strip():
            lines.append("")
        lines[-1] += piece
    tail = f" (dof {dof})"
    if len(lines[-1]) + len(tail) > width:
        lines.append("")
    lines[-1] += tail
    return "\n".join(line.strip() for line in lines)


def sheet_window(
    geometry: TaskGeometry, poses: Iterable[np.ndarray] = ()
) -> tuple[float, float, float, float]:
    """The panel window ``(x_min, x_max, y_min, y_max)``, m: the fixtures and the part at
    every pose of ``poses`` (each (x m, y m, θ rad, δ m)), with a margin."""
    points = [np.array(f.points, dtype=float) for f in geometry.task.fixtures]
    points += [geometry.spindle_vertices(np.asarray(q, dtype=float)) for q in poses]
    every = np.concatenate(points)
    lo, hi = every.min(0), every.max(0)
    pad = WINDOW_MARGIN * float(max(hi - lo))
    return (lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad)


def draw_formation(
    ax,
    geometry: TaskGeometry,
    q: np.ndarray,
    primitives=(),
    title: str = "",
    window: tuple[float, float, float, float] | None = None,
) -> None:
    """Draw the fixtures, the part at pose ``q`` and the contact points on ``ax``.

    Parameters
    ----------
    ax
        A matplotlib axes.
    geometry
        The task.
    q
        The part's pose (x m, y m, θ rad, δ m), shape (4,).
    primitives
        Labels of the primitives whose contact points are marked.
    title
        The panel's title.
    window
        ``(x_min, x_max, y_min, y_max)``, m (default: :func:`sheet_window` of ``q``).
    """
    from matplotlib.patches import Polygon

    for fixture in geometry.task.fixtures:
        ax.add_patch(
            Polygon(fixture.points, closed=True, facecolor="0.8", edgecolor="0.3", linewidth=0.6)
        )
    v = geometry.spindle_vertices(q)
    ax.add_patch(Polygon(v, closed=True, facecolor="#9ecae1", edgecolor="#08519c", linewidth=0.6))
    moved = set(geometry.head_vertices)
    names = geometry.part_vertices
    for k in range(len(names)):  # the compliant element's face (the spindle's head face)
        nxt = (k + 1) % len(names)
        if {names[k], names[nxt]} <= moved:
            ax.plot(v[[k, nxt], 0], v[[k, nxt], 1], color="#e6550d", linewidth=1.6)
    for label in primitives:
        p = geometry.contact_point(q, label)
        ax.plot(p[0], p[1], "o", color="#d62728", markersize=2.5)
    if window is None:
        window = sheet_window(geometry, [q])
    ax.set_xlim(window[0], window[1])
    ax.set_ylim(window[2], window[3])
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(title, fontsize=5.5, pad=2)


def write_contact_sheet(
    catalogue: FormationCatalogue,
    path: str | Path,
    geometry: TaskGeometry | None = None,
    columns: int = 10,
) -> Path:
    """Draw every formation of ``catalogue`` in a grid and save it as PNG.

    Each panel: id, label and dof above; fixtures grey, the part blue with its compliant
    element's face (the spindle's head face) orange, contact points red. Every panel has
    the same window: the fixtures and the part at every witness.

    Parameters
    ----------
    catalogue
        The formations.
    path
        The PNG file to write.
    geometry
        The task (default: the bundled spindle task's).
    columns
        Panels per row.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    geometry = geometry or TaskGeometry()
    n = len(catalogue.formations)
    rows = math.ceil(n / columns)
    window = sheet_window(geometry, [np.array(f.witness) for f in catalogue.formations])
    aspect = (window[3] - window[2]) / (window[1] - window[0])
    lines = max(panel_title(f.id, f.label, f.dof).count("\n") + 1 for f in catalogue.formations)
    size = (columns * 1.6, rows * (1.6 * aspect + 0.12 + 0.1 * lines))
    fig, axes = plt.subplots(rows, columns, figsize=size, dpi=150, squeeze=False)
    axes = axes.ravel()
    for ax, f in zip(axes, catalogue.formations, strict=False):
        draw_formation(
            ax,
            geometry,
            np.array(f.witness),
            f.primitives,
            panel_title(f.id, f.label, f.dof),
            window,
        )
    for ax in axes[n:]:
        ax.axis("off")
    face = "; compliant face orange" if geometry.head_vertices else ""
    fig.suptitle(
        f"Contact formations of the {geometry.task.name} task ({n}){face}, contact points red",
        fontsize=8,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.98))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, metadata={"Software": None})
    plt.close(fig)
    return path
