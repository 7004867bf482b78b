"""The grid's 8-connected, octile, corner-safe graph as a scipy sparse matrix.

AGS itself searches with python-tcod; this independent formulation serves as
the reference shortest path in tests and as the scipy candidate in
``bench global --libraries``.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp


def step_slices(shape: tuple, dr: int, dc: int) -> tuple:
    """(here, there): index tuples of the cells of a grid of ``shape`` that have a neighbour
    (dr, dc) away, and of those neighbours, so ``a[here] & b[there]`` pairs them up."""
    h, w = shape
    r0, r1, c0, c1 = max(0, -dr), h - max(0, dr), max(0, -dc), w - max(0, dc)
    return (slice(r0, r1), slice(c0, c1)), (slice(r0 + dr, r1 + dr), slice(c0 + dc, c1 + dc))


def octile_graph(free: np.ndarray) -> sp.csr_matrix:
    """(h*w, h*w) edge costs [cells]: 1 straight, sqrt(2) diagonal, no corner cutting.

    Node ``r * w + c`` is cell (r, c); only steps between free cells are edges,
    and a diagonal step needs both cells it passes between to be free.
    """
    h, w = free.shape
    idx = np.arange(h * w).reshape(h, w)
    rows, cols, vals = [], [], []
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if not (dr or dc):
                continue
            here, there = step_slices(free.shape, dr, dc)
            ok = free[here] & free[there]
            if dr and dc:
                ok &= free[there[0], here[1]] & free[here[0], there[1]]
            src = idx[here][ok]
            rows.append(src)
            cols.append(src + dr * w + dc)
            vals.append(np.full(src.size, math.sqrt(2.0) if dr and dc else 1.0))
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(h * w, h * w))
