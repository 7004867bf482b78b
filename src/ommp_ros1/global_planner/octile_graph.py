"""The grid's 8-connected, octile, corner-safe graph as a scipy sparse matrix.

AGS itself searches with python-tcod; this independent formulation serves as
the reference shortest path in tests and as the scipy candidate in
``bench global --libraries``.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp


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
            r0, r1, c0, c1 = max(0, -dr), h - max(0, dr), max(0, -dc), w - max(0, dc)
            ok = free[r0:r1, c0:c1] & free[r0 + dr:r1 + dr, c0 + dc:c1 + dc]
            if dr and dc:
                ok &= free[r0 + dr:r1 + dr, c0:c1] & free[r0:r1, c0 + dc:c1 + dc]
            src = idx[r0:r1, c0:c1][ok]
            rows.append(src)
            cols.append(src + dr * w + dc)
            vals.append(np.full(src.size, math.sqrt(2.0) if dr and dc else 1.0))
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(h * w, h * w))
