"""The paper's behaviours (Section V), closed loop in the simulator, ROS-free.

Each scenario runs once per module (fixtures) and several properties are read
off the same run. Runs take 5-40 s of wall time each, so the file is marked
``slow``. The simulator budgets solves by iterations, not by the wall clock
(``SimConfig.solve_budget``), so each run is the same on a loaded machine; the
properties are chosen so that they hold with the fallbacks the planner is
designed to survive.
"""
from __future__ import annotations

import numpy as np
import pytest

from ommp_ros1.global_planner import GlobalPlannerConfig, ReplanConfig
from ommp_ros1.scenario import load_named
from ommp_ros1.sim.config import SimConfig
from ommp_ros1.sim.fleet import Fleet
from ommp_ros1.sim.output import TrajectoryWriter
from .simhelpers import alone, blocked_route, queue_pair

pytestmark = pytest.mark.slow
PASSAGE = (8.0, 12.0, 4.5, 5.5)  # x0, x1, y0, y1 of the queuing passage [m]


def simulate(scenario, tmp_path_factory, global_config=None, **config):
    """Run ``scenario``; returns the result (samples kept for the checks)."""
    folder = tmp_path_factory.mktemp(scenario.name)
    writer = TrajectoryWriter(folder / "trajectories.csv", [r.id for r in scenario.robots])
    result = Fleet(scenario, SimConfig(**config), global_config).run(writer)
    writer.close()
    return result


def robot(result, rid):
    return next(r for r in result.robots if r.id == rid)


def column(result, rid):
    return [r.id for r in result.robots].index(rid)


def entered(result, rid):
    """First sample time [s] at which ``rid`` is inside the passage."""
    i = column(result, rid)
    x, y = result.samples[:, i, 0], result.samples[:, i, 1]
    inside = (x >= PASSAGE[0]) & (x <= PASSAGE[1]) & (y >= PASSAGE[2]) & (y <= PASSAGE[3])
    assert inside.any(), f"{rid} never entered the passage"
    return float(result.sample_times[np.argmax(inside)])


def assert_safe(result):
    """Everyone arrived; no contact between robots or with the map; no wheel limit exceeded."""
    assert result.stop_reason == "all robots arrived", result.stop_reason
    assert not result.safety.collisions, result.safety.collisions[:3]
    assert result.safety.min_separation_m >= 2 * result.scenario.robot_radius - 1e-3
    assert not result.safety.obstacle_contacts, result.safety.obstacle_contacts[:3]
    for r in result.robots:
        assert r.plant.speed_excess == 0 and r.plant.accel_excess == 0, r.id
    speeds = np.abs(result.samples[:, :, 2:4])
    assert speeds.max() <= 2.0 + 1e-9


def assert_longest_undisturbed(result, tmp_path_factory):
    """The robot with the longest path arrives within 5 % of its arrival when alone."""
    longest = max(result.robots, key=lambda r: r.path_length_m)
    solo = simulate(alone(result.scenario, longest.id), tmp_path_factory)
    assert longest.arrived_at <= 1.05 * solo.robots[0].arrived_at, (longest.id, longest.arrived_at,
                                                                     solo.robots[0].arrived_at)


# ---- queuing --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def queue(tmp_path_factory):
    return simulate(queue_pair(), tmp_path_factory)


def test_queuing_longest_path_passes_first(queue):
    assert entered(queue, "far") < entered(queue, "near")
    assert not queue.safety.collisions


def test_queuing_nearer_robot_slows_or_halts_until_the_other_is_through(queue, tmp_path_factory):
    solo = simulate(alone(queue.scenario, "near"), tmp_path_factory)
    # Alone, "near" enters first; in the fleet it holds back until "far" is in.
    assert entered(solo, "near") < entered(queue, "far")
    assert entered(queue, "near") > entered(solo, "near") + 0.3  # so it slowed down (or halted)


def test_queuing_longest_path_virtually_undisturbed(queue, tmp_path_factory):
    assert_longest_undisturbed(queue, tmp_path_factory)


# ---- replan ---------------------------------------------------------------------------
# The regions go into the CloseList (the paper's alternative to the 10000 penalty): in
# penalty mode AGS's higher orders currently return a path through the region (reported).
CLOSED = GlobalPlannerConfig(replan=ReplanConfig(mode="closed"))


@pytest.fixture(scope="module")
def replanned(tmp_path_factory):
    return simulate(blocked_route(), tmp_path_factory, CLOSED)


def test_replan_flag_new_path_taken_only_when_faster(replanned):
    low = robot(replanned, "low")
    assert low.flags >= 1
    answers = [e for e in replanned.events if e.robot == "low"]
    assert answers and all(not e.error for e in answers)
    for e in answers:
        assert e.used_new == (e.t_new_s < e.t_old_s)
    assert low.replans == sum(e.used_new for e in answers) >= 1
    assert low.arrived_at is not None
    south = replanned.samples[:, column(replanned, "low"), 1] < 3.0
    assert south.any()  # it went round by the southern corridor


def test_replan_off_arrives_later(replanned, tmp_path_factory):
    fixed = simulate(blocked_route(), tmp_path_factory, CLOSED, replan=False, stall_time_s=8.0,
                     max_time_s=40.0)
    low = robot(fixed, "low")
    assert not fixed.events and low.replans == 0
    assert low.arrived_at is None or low.arrived_at > robot(replanned, "low").arrived_at
    if low.arrived_at is None:  # it waited behind the parked robot until the run stopped
        assert fixed.deadlock is not None and "low" in [r["id"] for r in fixed.deadlock["robots"]]


# ---- warehouse and random -------------------------------------------------------------
@pytest.fixture(scope="module")
def warehouse(tmp_path_factory):
    return simulate(load_named("warehouse", 8), tmp_path_factory)


def test_warehouse_8_all_arrive_safely(warehouse):
    assert_safe(warehouse)


def test_warehouse_8_longest_path_virtually_undisturbed(warehouse, tmp_path_factory):
    assert_longest_undisturbed(warehouse, tmp_path_factory)


@pytest.fixture(scope="module")
def random_scene(tmp_path_factory):
    return simulate(load_named("random", 8), tmp_path_factory)


def test_random_all_arrive_safely(random_scene):
    assert_safe(random_scene)


def test_random_longest_path_virtually_undisturbed(random_scene, tmp_path_factory):
    assert_longest_undisturbed(random_scene, tmp_path_factory)
