"""One-way corridors: traffic rules for corridors too narrow for two robots to pass.

OM-MP plans every robot on its own and resolves conflicts locally, so two robots
that meet head-on in a corridor narrower than two robots stand nose to nose: the
higher one waits for the lower to give way, and the lower one's 1.5 s horizon
never backs it out (MovingAI warehouse-10-20-10-2-1 with 100 robots stopped so with
44 robots in its 1 m aisles). A warehouse's answer is a traffic rule: narrow
corridors are one-way, in alternate directions, so robots in one corridor all
drive the same way and only ever queue behind each other. Here the rule is put
into the graph the global planner searches: a step against a corridor's
direction, from or into one of its cells, is not an edge.

A cell lies in a horizontal corridor when the free run through it across the
corridor (its column) is narrower than ``max_width_m`` and the run along it (its
row) at least ``min_length_m``; vertical corridors likewise. Where two corridors
cross, both runs are long, so crossings carry no rule. Corridors on the same row
(or column) band form one line and share a direction; successive lines alternate,
as one-way streets do. A line whose rule would leave some free cell unable to
reach another that it reaches without the rules stays two-way (checked on the
directed 4-connected graph, which with no corner cutting reaches what the
8-connected one does).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, List, Optional, Tuple

import cv2
import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .ags import coarsen_min
from .config import OneWayConfig
from .octile_graph import step_slices

Step = Tuple[int, int]
STEPS: Tuple[Step, ...] = tuple((dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc)


@dataclass(frozen=True)
class OneWay:
    """Direction of travel per cell: ``rows`` +1 / -1 along increasing / decreasing row
    index (vertical corridors), ``cols`` likewise along columns (horizontal ones), 0 free.

    Attributes:
        rows, cols: int8 (height, width).
        two_way_lines: corridor lines left two-way to keep every cell reachable.
    """

    rows: np.ndarray
    cols: np.ndarray
    two_way_lines: int = 0

    def allowed(self) -> Dict[Step, np.ndarray]:
        """Per step (dr, dc): bool (height, width), True where the step may start."""
        return step_masks(self.rows, self.cols)

    def coarsened(self, factor: int) -> "OneWay":
        """The rules on a grid of ``factor`` x ``factor`` blocks: a block takes the
        direction its cells agree on (a block holding both directions gets none)."""
        return OneWay(_coarsen_sign(self.rows, factor), _coarsen_sign(self.cols, factor), self.two_way_lines)


def run_lengths(mask: np.ndarray) -> np.ndarray:
    """int32 length [cells] of the run of True cells along axis 1 through each cell (0 if False)."""
    h, w = mask.shape
    padded = np.zeros((h, w + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    edges = np.diff(padded, axis=1)
    starts, ends = np.argwhere(edges == 1), np.argwhere(edges == -1)  # both row-major
    lengths = ends[:, 1] - starts[:, 1]
    out = np.zeros((h, w), dtype=np.int32)
    rows = np.repeat(starts[:, 0], lengths)
    offsets = np.arange(lengths.sum()) - np.repeat(np.cumsum(lengths) - lengths, lengths)
    out[rows, np.repeat(starts[:, 1], lengths) + offsets] = np.repeat(lengths, lengths)
    return out


def corridor_cells(passable: np.ndarray, resolution: float, cfg: OneWayConfig) -> Tuple[np.ndarray, np.ndarray]:
    """bool masks (horizontal, vertical) of the cells in narrow corridors of ``passable``."""
    along_row, along_col = run_lengths(passable), run_lengths(passable.T).T
    narrow, long_ = cfg.max_width_m / resolution, cfg.min_length_m / resolution
    horizontal = passable & (along_col < narrow) & (along_row >= long_)
    vertical = passable & (along_row < narrow) & (along_col >= long_)
    return horizontal, vertical


def corridor_lines(mask: np.ndarray, axis: int) -> List[np.ndarray]:
    """Cells of ``mask`` grouped into lines: its corridors (4-connected pieces) with the same
    band across (rows for axis 0, columns for axis 1), in band order."""
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=4)
    first, size = (cv2.CC_STAT_TOP, cv2.CC_STAT_HEIGHT) if axis == 0 else (cv2.CC_STAT_LEFT, cv2.CC_STAT_WIDTH)
    bands: Dict[Tuple[int, int], List[int]] = {}
    for label in range(1, count):
        start = int(stats[label, first])
        bands.setdefault((start, start + int(stats[label, size])), []).append(label)
    return [np.isin(labels, bands[key]) for key in sorted(bands)]


def step_masks(rows: np.ndarray, cols: np.ndarray) -> Dict[Step, np.ndarray]:
    """Per step: where it may start; a step against a cell's direction may neither leave it
    nor enter it (``np.roll`` wraps, but wrapped edges lead off the grid and are never taken)."""
    out = {}
    for dr, dc in STEPS:
        against = ((rows * dr) < 0) | ((cols * dc) < 0)
        out[dr, dc] = ~(against | np.roll(against, (-dr, -dc), (0, 1)))
    return out


def strongly_connected(free: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> bool:
    """True if every free cell reaches every free cell of its 4-connected component under the rules."""
    h, w = free.shape
    idx = np.arange(h * w).reshape(h, w)
    allowed = step_masks(rows, cols)
    src, dst = [], []
    for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
        here, there = step_slices(free.shape, dr, dc)
        ok = free[here] & free[there] & allowed[dr, dc][here]
        cells = idx[here][ok]
        src.append(cells)
        dst.append(cells + dr * w + dc)
    src, dst = np.concatenate(src), np.concatenate(dst)
    graph = sp.csr_matrix((np.ones(src.size, dtype=np.int8), (src, dst)), shape=(h * w, h * w))
    strong = connected_components(graph, directed=True, connection="strong")[0]
    weak = connected_components(graph, directed=True, connection="weak")[0]
    return strong == weak


def one_way_rules(passable: np.ndarray, free: np.ndarray, resolution: float,
                  cfg: OneWayConfig) -> Optional[OneWay]:
    """The one-way rules of a map, or None when it has no narrow corridor.

    Args:
        passable: bool (height, width), the map's free cells (corridor widths are
            measured on the map, not on the configuration space).
        free: bool (height, width), the searched configuration space (reachability).
        resolution: cell size [m].
        cfg: widths and lengths.
    """
    horizontal, vertical = corridor_cells(passable, resolution, cfg)
    lines = [(line, "cols") for line in corridor_lines(horizontal, 0)]
    lines += [(line, "rows") for line in corridor_lines(vertical, 1)]
    if not lines:
        return None
    rows, cols = np.zeros(free.shape, np.int8), np.zeros(free.shape, np.int8)
    sign = {"rows": 1, "cols": 1}
    for line, kind in lines:
        target = rows if kind == "rows" else cols
        target[line] = sign[kind]
        sign[kind] = -sign[kind]
    if strongly_connected(free, rows, cols):
        return OneWay(rows, cols)
    return _keep_reachable(free, lines, rows, cols)


def _keep_reachable(free: np.ndarray, lines, rows: np.ndarray, cols: np.ndarray) -> OneWay:
    """Add the lines one by one, each only if every cell stays reachable (the slow path)."""
    kept_rows, kept_cols = np.zeros_like(rows), np.zeros_like(cols)
    dropped = 0
    for line, kind in lines:
        source, target = (rows, kept_rows) if kind == "rows" else (cols, kept_cols)
        target[line] = source[line]
        if not strongly_connected(free, kept_rows, kept_cols):
            target[line] = 0
            dropped += 1
    return OneWay(kept_rows, kept_cols, dropped)


def _coarsen_sign(values: np.ndarray, factor: int) -> np.ndarray:
    # a block holds a sign if its smallest negated indicator is -1 (coarsen_min's padding is 0)
    plus = coarsen_min(-(values > 0).astype(np.int8), factor) < 0
    minus = coarsen_min(-(values < 0).astype(np.int8), factor) < 0
    return (plus & ~minus).astype(np.int8) - (minus & ~plus).astype(np.int8)
