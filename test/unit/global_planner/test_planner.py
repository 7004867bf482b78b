"""GlobalPlanner: safe, exact-ended, short paths; every failure named; the fleet keeps going."""
from __future__ import annotations

import numpy as np
import pytest

from ommp_ros1.errors import GoalOccupied, NoPathFound, OutsideMap, StartOccupied
from ommp_ros1.geometry import Pose2D
from ommp_ros1.global_planner import AgsConfig, GlobalPath, GlobalPlanner, GlobalPlannerConfig

from .conftest import RES, corridor_map, disc_clear, island_map, random_map, split_map, warehouse_map

RADIUS = 0.35
TRIPS = {
    "island": [((1.0, 1.0), (9.0, 5.0)), ((1.0, 3.0), (9.0, 3.2)), ((5.0, 0.6), (5.0, 5.4))],
    "corridor": [((1.0, 1.0), (9.0, 5.0)), ((2.0, 3.0), (8.0, 3.0))],
    "warehouse": [((0.8, 0.8), (11.2, 7.2)), ((0.8, 7.2), (11.2, 0.8)), ((0.8, 4.0), (11.2, 4.4))],
    "random": [((0.8, 0.8), (9.2, 7.2)), ((0.8, 7.2), (9.2, 0.8)), ((0.8, 4.0), (9.2, 4.0))],
}
MAPS = {"island": island_map, "corridor": corridor_map, "warehouse": warehouse_map, "random": random_map}


def _planner(name, **ags):
    return GlobalPlanner(MAPS[name](), GlobalPlannerConfig(ags=AgsConfig(**ags)))


@pytest.mark.parametrize("coarsen", [1, 2])
@pytest.mark.parametrize("name", sorted(TRIPS))
def test_paths_are_safe_exact_ended_finely_sampled_and_short(name, coarsen):
    planner = _planner(name, coarsen=coarsen)
    shortest = GlobalPlanner(planner.map, GlobalPlannerConfig(
        ags=AgsConfig(order=1, coarsen=1, heuristic_weight=1.0)))
    for start, goal in TRIPS[name]:
        path = planner.plan("r1", start, goal)
        assert np.allclose(path.xy[0], start) and np.allclose(path.xy[-1], goal)
        assert disc_clear(planner.map, path.xy, RADIUS) >= RADIUS
        assert np.linalg.norm(np.diff(path.xy, axis=0), axis=1).max() <= 0.05
        assert np.allclose(path.weight, path.length_m - path.s)
        assert path.weight[0] == pytest.approx(path.length_m) and path.weight[-1] == 0.0
        assert len(path.orders) == 4
        grid_length = RES * _octile(shortest.plan("r1", start, goal).orders[0])
        assert abs(path.length_m - grid_length) <= 0.10 * grid_length


def _octile(xy: np.ndarray) -> float:
    steps = np.round(np.abs(np.diff(xy, axis=0)) / RES).sum(axis=1)
    return float(np.count_nonzero(steps == 1) + np.sqrt(2) * np.count_nonzero(steps == 2))


@pytest.mark.parametrize("name", ["warehouse", "random"])
def test_order_n_curve_keeps_at_least_order_one_clearance(name):
    """Order 4's fitted curve is no closer to obstacles than order 1's.

    Both pass the map's narrowest spots, where the fit places them within a cell
    of the configuration-space border; so "no smaller" is checked to half a cell.
    """
    one = _planner(name, order=1)
    four = _planner(name, order=4)
    for start, goal in TRIPS[name]:
        c1 = disc_clear(one.map, one.plan("a", start, goal).xy, 2.0)
        c4 = disc_clear(four.map, four.plan("a", start, goal).xy, 2.0)
        assert c4 >= c1 - RES / 2


def test_higher_orders_keep_further_from_corners_on_the_island():
    one, four = _planner("island", order=1), _planner("island", order=4)
    start, goal = (1.0, 1.0), (9.0, 5.0)
    c1 = disc_clear(one.map, one.plan("a", start, goal).xy, 2.0)
    c4 = disc_clear(four.map, four.plan("a", start, goal).xy, 2.0)
    assert c4 > c1 + 0.05


def test_pose2d_start_and_goal_are_accepted():
    path = _planner("island").plan("r1", Pose2D(1.0, 1.0, 0.3), Pose2D(9.0, 5.0, 1.0))
    assert isinstance(path, GlobalPath) and np.allclose(path.xy[-1], (9.0, 5.0))


@pytest.mark.parametrize("start, goal, error, where", [
    ((1.0, 1.0), (12.0, 3.0), OutsideMap, r"robot bad: goal \(12\.000, 3\.000\) m, cell \(60, 240\)"),
    ((1.0, 1.0), (5.0, 3.0), GoalOccupied, r"robot bad: goal .* cell \(60, 100\)"),
    ((5.0, 3.0), (1.0, 1.0), StartOccupied, r"robot bad: start .* cell \(60, 100\)"),
    ((-1.0, 1.0), (1.0, 1.0), OutsideMap, r"robot bad: start .* cell \(20, -20\)"),
    ((1.0, 0.08), (1.0, 1.0), StartOccupied, r"cell \(1, 20\)"),  # deeper than the escape bound
])
def test_bad_endpoints_raise_the_right_error_naming_robot_and_cell(start, goal, error, where):
    with pytest.raises(error, match=where) as info:
        _planner("island").plan("bad", start, goal)
    assert info.value.robot == "bad" and len(info.value.cell) == 2


def test_unreachable_goal_raises_no_path_found():
    planner = GlobalPlanner(split_map())
    with pytest.raises(NoPathFound, match=r"robot r2: goal cell \(60, 180\)") as info:
        planner.plan("r2", (1.0, 3.0), (9.0, 3.0))
    assert info.value.cell == (60, 180)


@pytest.mark.parametrize("workers", [1, 2])
def test_fleet_planning_keeps_going_past_bad_robots(workers):
    planner = GlobalPlanner(island_map(), GlobalPlannerConfig(workers=workers))
    robots = [("ok1", (1.0, 1.0), (9.0, 5.0)), ("off", (1.0, 1.0), (20.0, 1.0)),
              ("ok2", (1.0, 5.0), (9.0, 1.0)), ("wall", (5.0, 3.0), (1.0, 1.0))]
    out = planner.plan_fleet(robots)
    assert list(out) == ["ok1", "off", "ok2", "wall"]
    assert isinstance(out["ok1"], GlobalPath) and isinstance(out["ok2"], GlobalPath)
    assert isinstance(out["off"], OutsideMap) and isinstance(out["wall"], StartOccupied)


def test_fleet_rejects_duplicate_ids():
    with pytest.raises(ValueError, match="unique"):
        GlobalPlanner(island_map()).plan_fleet([("a", (1, 1), (2, 2)), ("a", (1, 2), (2, 1))])


def test_start_equal_goal_gives_a_point_path():
    path = _planner("island").plan("r", (1.0, 1.0), (1.0, 1.0))
    assert np.allclose(path.xy, (1.0, 1.0), atol=1e-6) and path.length_m < 1e-6


@pytest.mark.parametrize("start, goal, moved", [((0.42, 3.0), (9.0, 3.0), "start"),
                                                ((1.0, 3.0), (9.59, 3.0), "goal")])
def test_poses_inside_the_margin_are_joined_by_a_safe_segment(start, goal, moved):
    """0.37 m / 0.36 m from the wall: the disc is clear, the cell is not."""
    planner = _planner("island")
    with pytest.raises((StartOccupied, GoalOccupied)):
        planner.cell_of("m", moved, start if moved == "start" else goal)
    path = planner.plan("m", start, goal)
    assert np.allclose(path.xy[0], start) and np.allclose(path.xy[-1], goal)
    assert np.linalg.norm(np.diff(path.xy, axis=0), axis=1).max() <= 0.05
    assert disc_clear(planner.map, path.xy, RADIUS) >= RADIUS
    assert np.allclose(path.weight, path.s[-1] - path.s) and len(path.yaw) == len(path.xy)


def test_a_disc_that_touches_the_wall_too_deeply_is_still_start_occupied():
    """A start 0.34 m from the wall now escapes (test_start_escape.py); 0.03 m from it the disc
    overlaps by 0.32 m, deeper than the 0.3 m bound."""
    with pytest.raises(StartOccupied, match=r"robot t: start \(0\.080, 3\.000\) m.* by 0\.320 m"):
        _planner("island").plan("t", (0.08, 3.0), (9.0, 3.0))
