"""One-way corridors: which cells are corridors, their alternating directions, reachability,
and the global planner's paths that keep to them."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ommp_ros1.global_planner import GlobalPlanner, GlobalPlannerConfig, OneWayConfig
from ommp_ros1.global_planner.one_way import corridor_cells, one_way_rules, run_lengths, strongly_connected
from ommp_ros1.gridmap import GridMap

RES = 0.1


def lattice_map() -> GridMap:
    """16 m x 7.2 m: 2 m open strips left and right, between them two rows of 3 m x 2 m
    shelves, 1 m aisles along x (rows 1-10, 31-40, 61-70) and 1 m gaps along y."""
    d = np.zeros((72, 160), np.int8)
    d[0, :] = d[-1, :] = d[:, 0] = d[:, -1] = 100
    for r0 in (11, 41):  # shelf rows 11-30 and 41-60 (2 m)
        for c0 in (20, 60, 100):  # shelves 30 cells (3 m) long, gaps 10 cells (1 m)
            d[r0:r0 + 20, c0:c0 + 30] = 100
    return GridMap(d, RES, source="lattice")


def bridge_map() -> GridMap:
    """Two 4 m rooms joined by one 1 m corridor, 3 m long: the only way between them."""
    d = np.zeros((60, 110), np.int8)
    d[0, :] = d[-1, :] = d[:, 0] = d[:, -1] = 100
    d[:, 40:70] = 100
    d[25:35, 40:70] = 0
    return GridMap(d, RES, source="bridge")


def planner(grid: GridMap, enabled: bool = True) -> GlobalPlanner:
    return GlobalPlanner(grid, replace(GlobalPlannerConfig(), one_way=OneWayConfig(enabled=enabled)))


def test_run_lengths_along_rows():
    mask = np.array([[1, 1, 0, 1], [0, 1, 1, 1]], bool)
    assert run_lengths(mask).tolist() == [[2, 2, 0, 1], [0, 3, 3, 3]]


def test_aisles_and_gaps_are_corridors_and_crossings_are_not():
    grid = lattice_map()
    horizontal, vertical = corridor_cells(~grid.blocked, RES, OneWayConfig())
    assert horizontal[35, 35] and not vertical[35, 35]  # an aisle between two shelves
    assert vertical[20, 55] and not horizontal[20, 55]  # a gap between two shelves
    assert not horizontal[35, 55] and not vertical[35, 55]  # where the gap crosses the aisle
    assert not (horizontal | vertical)[40, 5]  # the open strip


def test_successive_lines_alternate_and_every_cell_stays_reachable():
    p = planner(lattice_map())
    rules = p.one_way
    assert rules.two_way_lines == 0
    aisles = [rules.cols[r, 35] for r in (5, 35, 65)]
    assert aisles == [1, -1, 1]
    gaps = [rules.rows[20, c] for c in (55, 95)]
    assert gaps == [1, -1]
    assert strongly_connected(p.free, rules.rows, rules.cols)


def test_the_only_corridor_between_two_rooms_stays_two_way():
    grid = bridge_map()
    plain = planner(grid, enabled=False)
    rules = one_way_rules(~grid.blocked, plain.free, RES, OneWayConfig())
    assert rules is not None and rules.two_way_lines == 1
    assert not rules.cols.any() and not rules.rows.any()
    assert one_way_rules(np.ones((30, 30), bool), np.ones((30, 30), bool), RES, OneWayConfig()) is None


def test_a_path_against_an_aisle_goes_round_by_the_next_one():
    grid = lattice_map()
    one_way, plain = planner(grid), planner(grid, enabled=False)
    west, east = (3.0, 3.55), (13.0, 3.55)  # both ends in the middle aisle (rows 31-40), which runs -x
    with_rule = one_way.plan("r", east, west)
    assert with_rule.length_m == pytest.approx(plain.plan("r", east, west).length_m, rel=0.02)
    back = one_way.plan("r", west, east)
    assert back.length_m > plain.plan("r", west, east).length_m + 2.0  # round by another aisle
    rows, cols = grid.world_to_cell(back.xy[:, 0], back.xy[:, 1])
    dx = np.diff(back.xy[:, 0])
    in_aisle = one_way.one_way.cols[rows[:-1], cols[:-1]]
    assert not ((in_aisle * dx) < -1e-9).any()  # never against an aisle's direction


def test_the_rule_is_off_by_default_and_validated():
    assert GlobalPlannerConfig().one_way.enabled is False
    assert planner(lattice_map(), enabled=False).one_way is None
    with pytest.raises(ValueError, match="max_width_m"):
        OneWayConfig(max_width_m=0.0).validate()


def test_a_robot_shut_in_by_a_parked_robot_backs_out_against_the_rule():
    # the middle aisle runs -x; a robot parked in it shuts in the robot behind (east of) it
    p = planner(lattice_map())
    here, parked, goal = (6.5, 3.55), np.array([[5.7, 3.55]]), (1.0, 3.55)
    out = p.replan("r", here, goal, closed_xy=parked, closed_radius_m=0.85)
    assert np.allclose(out.xy[0], here) and np.allclose(out.xy[-1], goal)
    assert out.xy[1:40, 0].max() > here[0] + 0.3  # backs out east, against the aisle
    assert np.hypot(*(out.xy - parked[0]).T).min() >= 0.75
