"""One interval mesh holding every line of a system, so one assembly call covers all lines.

Line k occupies [o_k, o_k + L_k] of the mesh coordinate (o_k its offset); lines do not share
vertices, so each is a separate connected component.  Cells of line k carry tag k, its
interior facets tag k, its ends tags ``START + k`` (s = 0) and ``END + k`` (s = L).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from dolfinx import mesh as dmesh

from . import compat

START = 1000
END = 2000


@dataclass
class LineMesh:
    """Where one line lives in the shared mesh.

    Attributes:
        offset: o_k, mesh coordinate of s = 0 [m].  length: L [m].  elements: N.
        cells: local cell indices of the line, ordered by s.
    """

    offset: float
    length: float
    elements: int
    cells: np.ndarray


def build_mesh(lengths, elements, gap: float = 1.0):
    """The shared mesh, its cell and facet tags, and a :class:`LineMesh` per line."""
    pts, cells, offsets = [], [], []
    off, base = 0.0, 0
    for length, n in zip(lengths, elements, strict=True):
        x = off + np.linspace(0.0, length, n + 1)
        pts.append(x)
        cells.append(base + np.column_stack([np.arange(n), np.arange(1, n + 1)]))
        offsets.append(off)
        base += n + 1
        off += length + gap
    domain = compat.interval_mesh(np.concatenate(pts), np.vstack(cells))
    tdim = 1
    domain.topology.create_connectivity(0, tdim)
    domain.topology.create_connectivity(tdim, 0)

    cell_ent, cell_val, fac_ent, fac_val, lines = [], [], [], [], []
    # Tolerances relative to the coordinates' size (a fixed 1e-12 is below the spacing of
    # doubles near a long line's offset) and far below the gap between lines.
    eps = 1e-9 * max(off, 1.0)
    for k, (o, length, n) in enumerate(zip(offsets, lengths, elements, strict=True)):
        tol = max(1e-9 * max(length, 1.0), eps)
        inside = dmesh.locate_entities(
            domain, tdim, lambda x, o=o, L=length: (x[0] > o - eps) & (x[0] < o + L + eps)
        )
        if len(inside) != n:
            raise RuntimeError(f"mesh: line {k} has {len(inside)} cells located, expected {n}")
        mid = np.array([compat.cell_vertex_coordinates(domain, c).mean() for c in inside])
        order = inside[np.argsort(mid)]
        lines.append(LineMesh(o, length, n, order))
        cell_ent.append(order)
        cell_val.append(np.full(len(order), k))
        interior = dmesh.locate_entities(
            domain, 0, lambda x, o=o, L=length, t=tol: (x[0] > o + t) & (x[0] < o + L - t)
        )
        start = dmesh.locate_entities(domain, 0, lambda x, o=o, t=tol: np.abs(x[0] - o) < t)
        end = dmesh.locate_entities(
            domain, 0, lambda x, o=o, L=length, t=tol: np.abs(x[0] - o - L) < t
        )
        fac_ent += [interior, start, end]
        fac_val += [np.full(len(interior), k), [START + k], [END + k]]
    ctags = compat.cell_tags(domain, np.concatenate(cell_ent), np.concatenate(cell_val))
    ftags = compat.facet_tags(
        domain, np.concatenate(fac_ent), np.concatenate([np.asarray(v) for v in fac_val])
    )
    return domain, ctags, ftags, lines
