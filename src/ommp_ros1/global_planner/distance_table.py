"""The squared-distance table and the neighbour sets within the communication radius R.

``squared_distances`` is the paper's Gram form (Section III.D):
X̄ = (X⊙X)·1ᵀ, 𝒳 = X̄ + X̄ᵀ − 2XXᵀ (same for Y), Ξ = 𝒳 + 𝒴, all in numpy, O(m²)
memory. ``neighbour_sets`` reads each robot's set {j ≠ i : Ξ[i, j] <= R²} from it,
or (``method="kdtree"``) queries scipy's cKDTree, which needs no m × m table and
wins for large fleets (``bench global`` prints where).

``DistanceTable`` keeps the latest position of every robot of a fleet and answers
the neighbour sets by robot id; robots without a position yet have no neighbours
and are nobody's neighbour.
"""
from __future__ import annotations

from typing import Dict, List, Sequence, Tuple

import numpy as np
from scipy.spatial import cKDTree

METHODS = ("table", "kdtree")


def squared_distances(xy: np.ndarray) -> np.ndarray:
    """Squared Euclidean distances [m²] between all rows of ``xy`` (m, 2), Gram form."""
    xy = np.asarray(xy, dtype=float)
    x, y = xy[:, 0:1], xy[:, 1:2]
    xx, yy = x * x, y * y
    table = (xx + xx.T - 2.0 * x @ x.T) + (yy + yy.T - 2.0 * y @ y.T)
    np.maximum(table, 0.0, out=table)  # rounding can make tiny negatives
    np.fill_diagonal(table, 0.0)
    return table


def neighbour_sets(xy: np.ndarray, radius: float, method: str = "table") -> List[np.ndarray]:
    """For each row i of ``xy`` (m, 2), the sorted indices j ≠ i within ``radius`` [m].

    Rows containing NaN (unknown positions) get no neighbours and are nobody's.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    known = np.isfinite(xy).all(axis=1)
    out = [np.empty(0, dtype=np.int64) for _ in range(len(xy))]
    idx = np.nonzero(known)[0]
    if len(idx) < 2:
        return out
    if method == "table":
        close = squared_distances(xy[idx]) <= radius * radius
        np.fill_diagonal(close, False)
        for k, i in enumerate(idx):
            out[i] = idx[np.nonzero(close[k])[0]]
    else:
        for k, found in enumerate(cKDTree(xy[idx]).query_ball_point(xy[idx], radius)):
            found = sorted(j for j in found if j != k)
            out[idx[k]] = idx[np.asarray(found, dtype=np.int64)]
    return out


class DistanceTable:
    """Latest positions of a fleet and their neighbour sets.

    Args:
        robots: the fleet's robot ids, in a fixed order.
        radius: communication radius R [m].
        method: ``table`` (Gram form) or ``kdtree``.
    """

    def __init__(self, robots: Sequence[str], radius: float = 1.5, method: str = "table") -> None:
        if radius <= 0:
            raise ValueError(f"radius must be > 0, got {radius}")
        if method not in METHODS:
            raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
        self.robots = tuple(str(r) for r in robots)
        if len(set(self.robots)) != len(self.robots):
            raise ValueError(f"robot ids must be unique, got {self.robots}")
        self.radius = radius
        self.method = method
        self._index = {r: i for i, r in enumerate(self.robots)}
        self.xy = np.full((len(self.robots), 2), np.nan)

    def update(self, robot: str, x: float, y: float) -> None:
        """Record ``robot``'s position [m]; KeyError for an id not in the fleet."""
        if robot not in self._index:
            raise KeyError(f"unknown robot {robot!r}; fleet: {', '.join(self.robots)}")
        self.xy[self._index[robot]] = (x, y)

    def table(self) -> np.ndarray:
        """The current squared-distance table [m²] (NaN rows for unknown robots)."""
        return squared_distances(self.xy)

    def neighbours(self) -> Dict[str, List[str]]:
        """Every robot's neighbours within the radius, by id."""
        sets = neighbour_sets(self.xy, self.radius, self.method)
        return {r: [self.robots[j] for j in sets[i]] for i, r in enumerate(self.robots)}

    def neighbours_with_distance(self) -> Dict[str, List[Tuple[str, float]]]:
        """Every robot's neighbours within the radius with their distances [m], nearest first."""
        sets = neighbour_sets(self.xy, self.radius, self.method)
        out: Dict[str, List[Tuple[str, float]]] = {}
        for i, robot in enumerate(self.robots):
            near = sets[i]
            dist = np.hypot(*(self.xy[near] - self.xy[i]).T) if len(near) else np.empty(0)
            order = np.argsort(dist, kind="stable")
            out[robot] = [(self.robots[near[k]], float(dist[k])) for k in order]
        return out
