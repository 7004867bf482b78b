"""The MovingAI MAPF benchmark formats (``.map`` + ``.scen``) as ommp_ros1 scenarios.

A ``.map`` is an ASCII grid (row 0 at the top); ``.``, ``G`` and ``S`` are
passable, everything else is blocked. Each MovingAI cell becomes ``cell`` metres
square and is subdivided into pixels of at most 0.1 m, so that a robot's
radius can be represented in the configuration space. Map frame: origin at the
lower-left corner of the grid, x to the right, y up. A ``.scen`` line gives one
agent's start and goal cells (column, row from the top); agents are named
``a0``, ``a1``, ... in file order and start facing +x.
"""
from __future__ import annotations

import math
import os
from pathlib import Path
from typing import List, Tuple

import numpy as np

from .errors import MapError, ScenarioError
from .geometry import Pose2D
from .gridmap import FREE, OCCUPIED, GridMap

PASSABLE = ".GS"
MAX_PIXEL_M = 0.1


def load_movingai_map(path: str | os.PathLike, cell: float = 1.0) -> GridMap:
    """Read a MovingAI ``.map`` as a GridMap with cells of ``cell`` metres.

    Raises:
        MapError: unreadable file, bad header, wrong row count or length.
    """
    path = Path(path)
    if not (math.isfinite(cell) and cell > 0):
        raise MapError(f"{path}: cell size must be positive, got {cell}")
    rows = _read_grid(path)
    blocked = np.array([[ch not in PASSABLE for ch in row] for row in rows], dtype=bool)
    sub = subdivision(cell)
    fine = np.kron(np.flipud(blocked), np.ones((sub, sub), dtype=bool))
    data = np.where(fine, OCCUPIED, FREE).astype(np.int8)
    return GridMap(data=data, resolution=cell / sub, origin=(0.0, 0.0, 0.0), source=str(path))


def subdivision(cell: float) -> int:
    """Pixels per MovingAI cell edge so that a pixel is at most 0.1 m."""
    return max(1, int(math.ceil(cell / MAX_PIXEL_M - 1e-9)))


def load_movingai_scen(path: str | os.PathLike, grid_size: Tuple[int, int],
                       cell: float = 1.0) -> List[Tuple[str, Pose2D, Pose2D]]:
    """Read a ``.scen`` file as (id, start, goal) triples in map-frame metres.

    Args:
        path: the ``.scen`` file.
        grid_size: (width, height) of its ``.map`` in cells, checked per line.
        cell: cell edge length [m].

    Raises:
        ScenarioError: bad version line, a line without 9 fields, a size that
            does not match the map, or a cell off the map; the line is named.
    """
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError as err:
        raise ScenarioError(f"{path}: cannot read ({err.strerror})") from err
    if not lines or not lines[0].strip().startswith("version"):
        raise ScenarioError(f"{path}:1: expected a 'version 1' line")
    width, height = grid_size
    agents = []
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        agents.append(_parse_agent(path, number, line, width, height, cell, len(agents)))
    return agents


def _parse_agent(path: Path, number: int, line: str, width: int, height: int,
                 cell: float, index: int) -> Tuple[str, Pose2D, Pose2D]:
    fields = line.split("\t")
    if len(fields) != 9:
        raise ScenarioError(f"{path}:{number}: expected 9 tab-separated fields, got {len(fields)}")
    try:
        w, h, sx, sy, gx, gy = (int(v) for v in fields[2:8])
    except ValueError as err:
        raise ScenarioError(f"{path}:{number}: non-integer size or cell ({err})") from err
    if (w, h) != (width, height):
        raise ScenarioError(f"{path}:{number}: scenario is for a {w}x{h} map, the map is {width}x{height}")
    for name, (cx, cy) in (("start", (sx, sy)), ("goal", (gx, gy))):
        if not (0 <= cx < width and 0 <= cy < height):
            raise ScenarioError(f"{path}:{number}: {name} cell ({cx}, {cy}) is off the {width}x{height} map")

    def pose(cx: int, cy: int) -> Pose2D:
        return Pose2D((cx + 0.5) * cell, (height - 1 - cy + 0.5) * cell, 0.0)

    return f"a{index}", pose(sx, sy), pose(gx, gy)


def _read_grid(path: Path) -> List[str]:
    try:
        lines = path.read_text(encoding="ascii").splitlines()
    except (OSError, UnicodeDecodeError) as err:
        raise MapError(f"{path}: cannot read as an ASCII MovingAI map ({err})") from err
    header = {}
    for i, line in enumerate(lines[:4]):
        parts = line.split()
        if parts and parts[0] == "map":
            break
        if len(parts) == 2:
            header[parts[0]] = parts[1]
    if len(lines) < 4 or lines[3].strip() != "map" or "height" not in header or "width" not in header:
        raise MapError(f"{path}: expected the header 'type octile / height H / width W / map'")
    try:
        height, width = int(header["height"]), int(header["width"])
    except ValueError as err:
        raise MapError(f"{path}: height and width must be integers") from err
    rows = [row.rstrip("\r") for row in lines[4:4 + height]]
    if len(rows) != height:
        raise MapError(f"{path}: expected {height} rows, found {len(rows)}")
    for number, row in enumerate(rows, start=5):
        if len(row) != width:
            raise MapError(f"{path}:{number}: expected {width} characters, found {len(row)}")
    return rows
