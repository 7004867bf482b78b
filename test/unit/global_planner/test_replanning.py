"""Replanning: regions avoided (penalised or closed), map untouched, the travel-time choice."""
from __future__ import annotations

import numpy as np
import pytest

from ommp_ros1.errors import NoPathFound
from ommp_ros1.global_planner import GlobalPlanner, GlobalPlannerConfig, ReplanConfig
from ommp_ros1.global_planner.replanning import avoid_cost, choose_path, optimised_time

from .conftest import RADIUS_FREE, disc_clear, island_map

START, GOAL = (1.0, 2.6), (9.0, 2.6)
# A robot waiting in the lower gap beside the island blocks the short way.
BLOCKER = np.array([[5.0, 1.0], [5.2, 1.0], [4.8, 1.0]])


def _planner(**replan):
    return GlobalPlanner(island_map(), GlobalPlannerConfig(replan=ReplanConfig(**replan)))


def test_avoid_cost_marks_regions_and_keeps_endpoints_and_base():
    planner = _planner()
    base = planner.grid.base_cost
    before = base.copy()
    cost = avoid_cost(planner.map, base, np.array([[2.0, 1.0]]), planner.config.replan, keep=[(20, 40)])
    assert np.array_equal(base, before)
    assert cost[20, 40] == 1 and cost[20, 30] == 10000 and cost[20, 60] == 1
    closed = avoid_cost(planner.map, base, np.array([[2.0, 1.0]]), ReplanConfig(mode="closed"))
    assert closed[20, 40] == 0 and closed[20, 60] == 1
    assert np.array_equal(avoid_cost(planner.map, base, None, planner.config.replan), base)


@pytest.mark.parametrize("mode", ["penalty", "closed"])
def test_replan_goes_around_the_blocked_region(mode):
    planner = _planner(mode=mode)
    old = planner.plan("r", START, GOAL)
    new = planner.replan("r", START, GOAL, BLOCKER)
    gap = np.linalg.norm(new.xy[:, None, :] - BLOCKER[None], axis=2).min()
    assert np.linalg.norm(old.xy[:, None, :] - BLOCKER[None], axis=2).min() < 0.7
    assert gap >= 0.7 - 0.05
    assert new.xy[len(new.xy) // 2, 1] > 3.0  # it took the upper gap
    assert disc_clear(planner.map, new.xy, RADIUS_FREE) >= RADIUS_FREE
    assert np.allclose(new.xy[0], START) and np.allclose(new.xy[-1], GOAL)
    # the planner's own map and costs are unchanged: a plain plan is as before
    assert np.allclose(planner.plan("r", START, GOAL).xy, old.xy)


def test_closed_regions_that_cut_the_way_raise_no_path_found():
    wall = np.column_stack([np.full(60, 7.0), np.linspace(0.0, 6.0, 60)])
    with pytest.raises(NoPathFound, match="robot r: no path"):
        _planner(mode="closed").replan("r", START, GOAL, wall)


def test_detour_wins_when_the_old_path_means_waiting():
    planner = _planner()
    old = planner.plan("r", START, GOAL)
    new = planner.replan("r", START, GOAL, BLOCKER)
    assert new.length_m > old.length_m
    # 10 m passed in 10 s (1 m/s); the local plan waits 8 s to cover 1 m of the old path
    choice = choose_path(10.0, 10.0, new.length_m, t_opti_s=8.0, remain_m=old.length_m, pred_m=1.0)
    assert choice.use_new and choice.mean_speed_mps == pytest.approx(1.0)
    assert choice.t_old_s == pytest.approx(8.0 + old.length_m - 1.0)


def test_old_path_kept_when_the_wait_is_short():
    planner = _planner()
    old = planner.plan("r", START, GOAL)
    new = planner.replan("r", START, GOAL, BLOCKER)
    # the local plan covers 2 m of the old path in 2.5 s: barely slowed
    choice = choose_path(10.0, 10.0, new.length_m, t_opti_s=2.5, remain_m=old.length_m, pred_m=2.0)
    assert not choice.use_new and choice.t_new_s > choice.t_old_s


def test_choice_needs_a_speed_and_sane_inputs():
    assert choose_path(0.0, 0.0, 5.0, 1.0, 6.0, 1.0, v_ref_mps=0.5).t_new_s == pytest.approx(10.0)
    with pytest.raises(ValueError, match="no mean speed"):
        choose_path(0.0, 0.0, 5.0, 1.0, 6.0, 1.0)
    with pytest.raises(ValueError, match="finite"):
        choose_path(1.0, float("nan"), 5.0, 1.0, 6.0, 1.0)


# ---- penalty mode keeps every AGS order out of the penalised region ----------------------
# Two 1 m corridors round a block: the northern one is the short way and holds the region
# (a parked robot), the southern one is the longer way round. Order 1 avoids the region, and
# so must every higher order: their turning-point discs close the narrow southern corridor,
# and a search that only guarded path length went back through the region (shorter, but
# 10000 times dearer per cell).
def _two_corridors():
    from ommp_ros1.scenario_gen import draw
    return draw(14.0, 8.0, [(4.0, 3.0, 10.0, 5.0), (4.0, 6.0, 10.0, 8.0), (4.0, 0.0, 10.0, 2.0)])


@pytest.mark.parametrize("coarsen", [1, 2])
@pytest.mark.parametrize("order", [2, 3, 4])
def test_penalty_mode_keeps_every_order_out_of_the_region(coarsen, order):
    from ommp_ros1.global_planner.config import AgsConfig
    region, radius = np.array([[7.0, 5.5]]), 0.7
    cfg = GlobalPlannerConfig(ags=AgsConfig(order=order, coarsen=coarsen), replan=ReplanConfig(mode="penalty"))
    planner = GlobalPlanner(_two_corridors(), cfg)
    start, goal = (1.0, 4.3), (11.0, 4.3)
    plain = planner.plan("low", start, goal)
    assert np.hypot(*(plain.xy - region[0]).T).min() < radius  # the short way runs through it
    new = planner.replan("low", start, goal, region, radius)
    assert len(new.orders) == order
    for k, path in enumerate(new.orders, start=1):
        gap = np.hypot(*(path - region[0]).T).min()
        assert gap >= radius - 0.05 * coarsen, f"order {k} passes {gap:.3f} m from the region"
    assert np.hypot(*(new.xy - region[0]).T).min() >= radius - 0.05
    assert new.xy[len(new.xy) // 2, 1] < 3.0  # the southern corridor


def test_penalty_mode_order_one_leaves_the_search_box_to_go_round_the_region():
    # a 1.25 m corridor south of a long block; start and goal 2 m apart in it with the region
    # between them; the way round (via the north corridor, ~30 m) lies outside the 3 m box
    # around start and goal, where order 1 used to take the region instead
    from ommp_ros1.scenario_gen import draw
    planner = GlobalPlanner(draw(12.0, 10.0, [(2.0, 1.5, 10.0, 8.0)]),
                            GlobalPlannerConfig(replan=ReplanConfig(mode="penalty")))
    region, start, goal = np.array([[6.0, 0.9]]), (5.0, 0.9), (7.0, 0.9)
    new = planner.replan("r", start, goal, region, 0.7)
    for k, path in enumerate(new.orders, start=1):
        assert np.hypot(*(path - region[0]).T).min() >= 0.6, f"order {k} enters the region"
    assert new.length_m > 20.0 and new.xy[:, 1].max() > 8.0  # round by the north corridor


def test_closed_blockers_are_closed_for_search_and_fit_in_penalty_mode():
    planner = _planner()  # penalty mode: the blockers are closed all the same
    blocker = np.array([[5.0, 1.0]])
    new = planner.replan("r", START, GOAL, closed_xy=blocker)
    assert planner.blocker_radius_m == pytest.approx(0.75)
    assert np.hypot(*(new.xy - blocker[0]).T).min() >= 0.75 - 1e-9
    # standing 0.6 m from it (inside the disc), the robot still gets a way out, and it backs
    # away instead of slipping past the blocker closer than the disc (the gap beside it is open)
    here = (4.4, 1.0)
    out = planner.replan("r", here, GOAL, closed_xy=blocker)
    assert np.allclose(out.xy[0], here) and out.xy[:, 1].max() > 4.0  # round by the upper gap
    gap = np.hypot(*(out.xy - blocker[0]).T)
    assert gap.min() >= 0.6 - 1e-9 and gap[out.s > 0.3].min() >= 0.75
    # a blocker parked on the goal is not closed (no way round it): the plain path
    on_goal = planner.replan("r", START, GOAL, closed_xy=np.array([GOAL]))
    assert np.allclose(on_goal.xy, planner.plan("r", START, GOAL).xy)
    with pytest.raises(ValueError, match="closed_xy must be finite"):
        planner.replan("r", START, GOAL, closed_xy=np.array([[np.nan, 1.0]]))


def test_t_opti_is_s_pred_at_the_pace_capped_by_a_stall_and_by_the_limit():
    assert optimised_time(4.5, 1.5, 600.0) == pytest.approx(3.0)
    assert optimised_time(4.5, 1.5, 600.0, max_pace_mps=0.5) == pytest.approx(9.0)
    assert optimised_time(4.5, 1.5, 600.0, max_pace_mps=0.0) == pytest.approx(3.0)  # 0: no bound
    assert optimised_time(4.5, 0.0, 600.0) == 600.0  # no progress at all


def test_a_robot_inside_a_parked_robots_disc_beside_a_block_gets_a_path():
    """random-16 seed 5's r6 stood 0.755 m from r8 parked on its way (inside r8's 0.85 m disc), a
    block's corner 0.4 m to its north; every replan failed in the fit, the search had a path: it
    hugged the disc and cut the corners of closed cells (the search's diagonal steps knew only
    the map), which the fit's check rejects however close its refinement drew the curve."""
    from dataclasses import replace
    from ommp_ros1.scenario import load_named
    scenario = load_named("random", 16)
    planner = GlobalPlanner(scenario.map, replace(GlobalPlannerConfig(), robot_radius_m=scenario.robot_radius))
    parked, start, goal = np.array([[4.28, 6.08]]), (4.71, 6.70), (1.07, 5.28)
    path = planner.replan("r6", start, goal, closed_xy=parked, closed_radius_m=0.85)
    assert np.hypot(*(path.xy - parked[0]).T).min() >= 0.75 - 1e-9
    assert np.allclose(path.xy[0], start) and np.allclose(path.xy[-1], goal)
    # the planner's own check, on samples a quarter cell apart
    s = np.append(np.arange(0.0, path.length_m, 0.25 * planner.map.resolution), path.length_m)
    dense = np.column_stack([np.interp(s, path.s, path.xy[:, 0]), np.interp(s, path.s, path.xy[:, 1])])
    assert not planner.checker.hits(dense).any()
