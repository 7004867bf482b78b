"""A start whose disc overlaps an obstacle escapes along non-decreasing clearance; goals never do."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from ommp_ros1.errors import GoalOccupied, StartOccupied
from ommp_ros1.global_planner import GlobalPath, GlobalPlanner, GlobalPlannerConfig
from ommp_ros1.gridmap import GridMap
from ommp_ros1.local_planner.config import LocalPlannerConfig
from ommp_ros1.local_planner.sim import FleetSim

from .conftest import RADIUS_FREE as RADIUS
from .conftest import RES, disc_clear, island_map, planned_fleet, warehouse_map

WALL_X = RES  # the island's west wall covers x in [0, 0.05] m
BOUND = GlobalPlannerConfig().start_escape_depth_m
ISLAND = GlobalPlanner(island_map())
WAREHOUSE = GlobalPlanner(warehouse_map())
SHELF_Y = 1.25  # lower face of the shelf at rows 25-36, x in [2.5, 4.0] m


def _clearances(grid, a, b, step=1e-3):
    """Exact clearance [m] every ``step`` along the segment a -> b."""
    n = max(int(math.ceil(math.dist(a, b) / step)) + 1, 2)
    return np.array([grid.clearance_at(float(x), float(y), RADIUS + 0.2) for x, y in np.linspace(a, b, n)])


def assert_escapes(planner: GlobalPlanner, path: GlobalPath, start, goal) -> None:
    """The path starts at the pose, leaves along non-decreasing clearance until the disc is clear
    (checked every millimetre), keeps it clear to the end of the escape segment and after."""
    grid = planner.map
    depth = RADIUS - grid.clearance_at(start[0], start[1], RADIUS)
    assert np.allclose(path.xy[0], start) and np.allclose(path.xy[-1], goal)
    assert path.escape_m > 0
    head = path.s <= path.escape_m + 1e-9
    end = path.xy[np.nonzero(head)[0][-1]]
    assert math.dist(start, end) == pytest.approx(path.escape_m)
    (ux, uy), rel = (end - path.xy[0]) / path.escape_m, path.xy[head] - path.xy[0]
    line = ux * rel[:, 1] - uy * rel[:, 0]  # distance off the line start -> end [m]
    assert np.abs(line).max() < 1e-9  # one straight segment
    clear = _clearances(grid, path.xy[0], end)
    assert clear[0] == pytest.approx(RADIUS - depth) and clear[-1] >= RADIUS
    out = int(np.argmax(clear >= RADIUS))  # the first sample where the disc is clear
    assert np.diff(clear[:out + 1]).min(initial=0.0) >= -1e-9  # never deeper while overlapping
    assert clear[out:].min() >= RADIUS  # and never into another obstacle
    rest = path.xy[path.s >= path.escape_m - 1e-9]
    assert disc_clear(grid, rest, RADIUS) >= RADIUS
    # the configuration-space check passes everything after the escape, which alone starts inside
    rows, cols = grid.world_to_cell(path.xy[:, 0], path.xy[:, 1])
    free = planner.free[rows, cols]
    assert not free[0] and free[path.s >= path.escape_m - 1e-9].all()
    assert np.linalg.norm(np.diff(path.xy, axis=0), axis=1).max() <= 0.05 + 1e-9


@pytest.mark.parametrize("depth", [0.03, 0.15, 0.29])
def test_a_start_inside_a_wall_clearance_escapes_straight_out(depth):
    start, goal = (WALL_X + RADIUS - depth, 3.0), (9.0, 3.0)
    path = ISLAND.plan("w", start, goal)
    assert_escapes(ISLAND, path, start, goal)
    assert path.escape_m <= depth + ISLAND.inflation_m - RADIUS + 2 * RES  # the nearest way out


@pytest.mark.parametrize("depth", [0.03, 0.15])
def test_a_start_overlapping_a_shelf_escapes_into_its_aisle(depth):
    start, goal = (3.2, SHELF_Y - RADIUS + depth), (11.2, 7.2)
    path = WAREHOUSE.plan("s", start, goal)
    assert_escapes(WAREHOUSE, path, start, goal)
    assert path.escape_m <= depth + WAREHOUSE.inflation_m - RADIUS + 2 * RES


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(x=st.floats(3.3, 6.7), y=st.floats(1.3, 4.7))
def test_any_start_overlapping_the_island_by_at_most_the_bound_escapes(x, y):
    """Round the 2 m block, corners included: every such start is planned the same way."""
    clearance = ISLAND.map.clearance_at(x, y, RADIUS)
    assume(0.0 < clearance < RADIUS and RADIUS - clearance <= BOUND)
    goal = (1.0, 1.0) if x > 5.0 else (9.0, 5.0)
    assert_escapes(ISLAND, ISLAND.plan("i", (x, y), goal), (x, y), goal)


def test_a_disc_clear_start_has_no_escape():
    assert ISLAND.plan("c", (1.0, 3.0), (9.0, 3.0)).escape_m == 0.0
    assert ISLAND.plan("m", (0.42, 3.0), (9.0, 3.0)).escape_m == 0.0  # only the half-cell margin


@pytest.mark.parametrize("start, message", [
    ((0.08, 3.0), r"robot deep: start \(0\.080, 3\.000\) m, cell \(60, 1\), .*overlaps an obstacle by "
                  r"0\.320 m, deeper than start_escape_depth_m 0\.300 m"),
    ((0.03, 3.0), r"robot deep: start \(0\.030, 3\.000\) m, cell \(60, 0\), .*its centre is on an "
                  r"obstacle \(overlap >= 0\.350 m\)"),
    ((5.0, 3.0), r"robot deep: start \(5\.000, 3\.000\) m, cell \(60, 100\), .*centre is on an obstacle"),
])
def test_a_start_deeper_than_the_bound_is_start_occupied_naming_robot_cell_and_depth(start, message):
    with pytest.raises(StartOccupied, match=message) as info:
        ISLAND.plan("deep", start, (9.0, 3.0))
    assert info.value.robot == "deep" and len(info.value.cell) == 2


def test_a_zero_bound_turns_the_escape_off():
    planner = GlobalPlanner(island_map(), GlobalPlannerConfig(start_escape_depth_m=0.0))
    with pytest.raises(StartOccupied, match=r"robot z: .*overlaps an obstacle by 0\.030 m, deeper"):
        planner.plan("z", (WALL_X + RADIUS - 0.03, 3.0), (9.0, 3.0))


def test_a_start_with_no_straight_way_out_is_start_occupied():
    """A 0.6 m pocket closed on every side: the disc overlaps by 5 cm, every way out crosses a wall."""
    d = np.zeros((120, 120), np.int8)
    d[0, :] = d[-1, :] = d[:, 0] = d[:, -1] = 100
    d[50:70, 50:70] = 100
    d[52:64, 52:64] = 0
    planner = GlobalPlanner(GridMap(d, RES, source="pocket"))
    with pytest.raises(StartOccupied, match=r"robot p: start \(2\.900, 2\.900\) m, cell \(57, 57\), .*"
                                            r"overlaps an obstacle by 0\.050 m and no straight segment"):
        planner.plan("p", (2.9, 2.9), (1.0, 1.0))


@pytest.mark.parametrize("depth", [0.03, 0.15])
def test_a_goal_in_collision_is_still_goal_occupied(depth):
    goal = (10.0 - WALL_X - RADIUS + depth, 3.0)
    with pytest.raises(GoalOccupied, match=r"robot g: goal .* is in collision") as info:
        ISLAND.plan("g", (1.0, 3.0), goal)
    assert "overlaps" not in str(info.value) and info.value.robot == "g"


@pytest.mark.parametrize("mode", ["penalty", "closed"])
def test_replan_from_an_overlapping_start_avoids_regions_and_closed_blockers(mode):
    planner = GlobalPlanner(island_map(), _with_mode(mode))
    start, goal = (WALL_X + RADIUS - 0.15, 1.5), (9.0, 1.5)
    avoid = np.column_stack([np.linspace(2.0, 8.0, 25), np.full(25, 1.2)])
    blocker = np.array([[2.0, 1.0]])
    path = planner.replan("r", start, goal, avoid_xy=avoid, closed_xy=blocker)
    assert_escapes(planner, path, start, goal)
    assert np.hypot(*(path.xy - blocker[0]).T).min() >= planner.blocker_radius_m - RES
    assert path.xy[:, 1].max() > 2.0  # went round the regions north of the island's south aisle


def _with_mode(mode: str) -> GlobalPlannerConfig:
    base = GlobalPlannerConfig()
    return replace(base, replan=replace(base.replan, mode=mode))


def test_the_fleet_service_plans_and_replans_an_overlapping_robot():
    start = (WALL_X + RADIUS - 0.1, 3.0)
    with planned_fleet([("o", start, (9.0, 3.0)), ("k", (1.0, 1.0), (9.0, 5.0))]) as service:
        first = service.outcomes[0]
        assert first.robot == "o" and first.error is None and first.path.escape_m > 0
        service.update_state("o", *start, 1.0)
        service.replan("o", start, np.array([[5.0, 4.5]]), None)
        service.set_blockers([_Blocker("k", (1.0, 1.0))])
        assert service.wait_idle()
        replans = [o for o in service.outcomes if o.kind == "replan" and o.robot == "o"]
        assert replans and all(o.error is None for o in replans)
        assert_escapes(service.planner, replans[0].path, start, (9.0, 3.0))


class _Blocker:
    def __init__(self, robot: str, xy) -> None:
        self.robot, self.xy, self.reason, self.since_s = robot, xy, "stopped", 0.0


@pytest.mark.parametrize("depth", [0.03, 0.15])
def test_the_local_planner_drives_an_overlapping_robot_out_and_on_to_its_goal(depth):
    """The liveness this is for: closed loop on the ROS-free plant, the local planner's own radius."""
    local = LocalPlannerConfig()
    radius = local.model.robot_radius_m
    grid = warehouse_map()
    start, goal = (3.2, SHELF_Y - radius + depth), (6.2, 0.6)
    path = GlobalPlanner(grid, GlobalPlannerConfig(robot_radius_m=radius)).plan("r", start, goal)
    sim = FleetSim(local, grid)
    robot = sim.add("r", [start[0], start[1], 0.0, 0.0, 0.0], path.xy)  # facing along the shelf
    sim.run(6.0)
    trace = robot.trace
    clear = np.array([grid.clearance_at(x, y, radius + 0.2) for x, y in trace[:, 1:3]])
    out = int(np.argmax(clear >= radius))
    assert clear[out] >= radius and trace[out, 0] <= 2.0  # out of the shelf within 2 s
    assert clear.min() >= clear[0] - 1e-3 and clear[out:].min() >= radius - 1e-3  # never deeper, then clear
    assert math.dist(trace[-1, 1:3], goal) <= 0.1
