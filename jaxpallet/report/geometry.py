"""Figures of the cell: its obstacles as boxes in 3-D, tool paths through it, and each
path's closest approach marked (:mod:`jaxpallet.model.geometry`)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from jaxpallet.model.geometry import Box, Cell, clearances
from jaxpallet.report.plotting import pyplot, save_figure

FACES = ((0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5))
"""A box's faces, as indices into :meth:`~jaxpallet.model.geometry.Box.corners`."""


def draw_boxes(ax: Any, boxes: Sequence[Box], colour: Any = "tab:brown", alpha: float = 0.18) -> None:
    """Boxes as translucent solids on 3-D axes."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    for b in boxes:
        c = b.corners()
        ax.add_collection3d(Poly3DCollection([c[list(f)] for f in FACES], facecolor=colour, edgecolor="k", linewidths=0.3, alpha=alpha))


def closest_approach(cell: Cell, tool: np.ndarray, ends: float = 0.05) -> tuple[int, float, str]:
    """The sample of a tool path (N, 4: X, Y, Z, Φ) closest to the cell's obstacles (or
    floor), away from its ends (the first and last ``ends`` of the samples: a transfer's
    ends sit at the margin by design): its index, the clearance there (m, exact) and the
    obstacle's name."""
    arrays = cell.arrays()
    each = np.asarray(jax.vmap(lambda p: clearances(arrays, (p[0], p[1], p[2]), p[3], exact=True))(jnp.asarray(tool)))
    skip = int(ends * len(tool))
    inner = np.min(each, axis=1)[skip : len(tool) - skip]
    k = skip + int(np.argmin(inner))
    j = int(np.argmin(each[k]))
    return k, float(each[k, j]), cell.names()[j]


def paths_figure(
    path: Path, boxes: Sequence[Box], paths: Sequence[tuple[str, np.ndarray, Cell | None, str]], title: str, extra: Sequence[Box] = ()
) -> Path:
    """A 3-D figure: the boxes (``extra``, e.g. the cases still to come, fainter), and each
    path (label, tool poses (N, 4), its cell or None, line style) with its closest approach
    to its cell (away from its ends) marked, and named in the legend."""
    plt = pyplot()
    fig = plt.figure(figsize=(8.0, 6.6))
    ax = fig.add_subplot(projection="3d")
    draw_boxes(ax, boxes)
    draw_boxes(ax, extra, colour="tab:gray", alpha=0.05)
    everything = [b.corners() for b in (*boxes, *extra)]
    for (label, tool, cell, style), colour in zip(paths, plt.rcParams["axes.prop_cycle"].by_key()["color"], strict=False):
        ax.plot(tool[:, 0], tool[:, 1], tool[:, 2], style, color=colour, lw=1.6, label=label)
        everything.append(tool[:, :3])
        if cell is not None and cell.obstacles:
            k, c, name = closest_approach(cell, tool)
            ax.scatter([tool[k, 0]], [tool[k, 1]], [tool[k, 2]], color=colour, s=30, marker="o", depthshade=False)
            label = f"{label}; closest {c * 100:.1f} cm ({name})"
            ax.lines[-1].set_label(label)
    pts = np.concatenate(everything)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    mid, span = 0.5 * (lo + hi), float(np.max(hi - lo)) * 0.55
    ax.set(xlim=(mid[0] - span, mid[0] + span), ylim=(mid[1] - span, mid[1] + span), zlim=(max(0.0, mid[2] - span), mid[2] + span))
    ax.set(xlabel="X (m)", ylabel="Y (m)", zlabel="Z (m)", title=title)
    ax.legend(fontsize=7, loc="upper left")
    return save_figure(fig, path)


__all__ = ["FACES", "closest_approach", "draw_boxes", "paths_figure"]
