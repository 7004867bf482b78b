"""Maps made in code for the global planner tests (0.05 m cells, like the paper's warehouse)."""
from __future__ import annotations

from contextlib import contextmanager

import numpy as np
import pytest

from ommp_ros1.global_planner import GlobalPlanner
from ommp_ros1.global_planner.fleet import FleetService
from ommp_ros1.gridmap import GridMap

RES = 0.05
RADIUS_FREE = 0.35  # the default robot radius [m]


def _walled(h: int, w: int) -> np.ndarray:
    d = np.zeros((h, w), np.int8)
    d[0, :] = d[-1, :] = d[:, 0] = d[:, -1] = 100
    return d


def island_map() -> GridMap:
    """10 m x 6 m room with a 2 m x 2 m block in the middle."""
    d = _walled(120, 200)
    d[40:80, 80:120] = 100
    return GridMap(d, RES, source="island")


def corridor_map() -> GridMap:
    """Two 4 m rooms joined by a 1.2 m wide, 2 m long corridor."""
    d = _walled(120, 200)
    d[:, 80:120] = 100
    d[48:72, 80:120] = 0
    return GridMap(d, RES, source="corridor")


def warehouse_map() -> GridMap:
    """12 m x 8 m, 4 x 3 shelves of 1.5 m x 0.6 m with 1.3 m aisles."""
    d = _walled(160, 240)
    for c0 in range(50, 200, 44):
        for r0 in range(25, 140, 38):
            d[r0:r0 + 12, c0:c0 + 30] = 100
    return GridMap(d, RES, source="warehouse-like")


def random_map(seed: int = 3) -> GridMap:
    """10 m x 8 m with random 0.3-0.8 m boxes, left and right 1.5 m strips kept free."""
    rng = np.random.default_rng(seed)
    d = _walled(160, 200)
    for _ in range(25):
        r, c = rng.integers(5, 150), rng.integers(35, 160)
        hh, ww = rng.integers(6, 16, size=2)
        d[r:r + hh, c:c + ww] = 100
    return GridMap(d, RES, source=f"random-{seed}")


def split_map() -> GridMap:
    """A wall cuts the room in two halves with no opening."""
    d = _walled(120, 200)
    d[:, 98:102] = 100
    return GridMap(d, RES, source="split")


@pytest.fixture(params=["island", "corridor", "warehouse", "random"])
def any_map(request) -> GridMap:
    return {"island": island_map, "corridor": corridor_map, "warehouse": warehouse_map,
            "random": random_map}[request.param]()


def disc_clear(grid: GridMap, xy: np.ndarray, radius: float) -> float:
    """Smallest exact clearance [m] along ``xy`` and at the midpoints of its steps.

    Independent of the planner: GridMap.clearance_at measures the distance from a
    point to the nearest blocked cell square.
    """
    mids = 0.5 * (xy[1:] + xy[:-1])
    pts = np.concatenate([xy, mids])
    return min(grid.clearance_at(float(x), float(y), radius + 0.2) for x, y in pts)


@contextmanager
def planned_fleet(robots):
    """A running FleetService on the island map with every robot planned; ``.outcomes`` collects its reports."""
    outcomes = []
    service = FleetService(GlobalPlanner(island_map()), robots, outcomes.append)
    service.outcomes = outcomes
    service.start()
    try:
        service.plan_all()
        assert service.wait_idle()
        yield service
    finally:
        service.stop()
