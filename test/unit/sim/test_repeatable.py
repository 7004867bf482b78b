"""Repeatable runs: the same scenario gives byte-identical trajectories twice, and with the
solves spread over worker processes; no wall clock judges a solve (the node's limit is kept
only with ``solve_budget: wall``)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ommp_ros1.errors import InvalidState
from ommp_ros1.local_planner import LocalPlannerConfig, ReferencePath
from ommp_ros1.sim.config import SimConfig
from ommp_ros1.sim.fleet import Fleet
from ommp_ros1.sim.parallel import PlannerPool, Request, auto_workers
from ommp_ros1.sim.run import simulate
from .simhelpers import scene, two_routes

pytestmark = pytest.mark.slow


def crossing_four():
    """Four robots crossing an open 8 m x 8 m room in pairs: every robot meets two others."""
    return scene("crossing_four", 8.0, 8.0, [], [
        ("a", (1.0, 1.0, 0.0), (7.0, 7.0, 0.0)), ("b", (7.0, 7.0, 3.14), (1.0, 1.0, 3.14)),
        ("c", (1.0, 7.0, 0.0), (7.0, 1.0, 0.0)), ("d", (7.0, 1.0, 3.14), (1.0, 7.0, 3.14))])


def run_files(scenario, folder, **config):
    """Run and return (trajectories.csv bytes, the result)."""
    result = simulate(scenario, SimConfig(**config), folder, plots=False)
    return (folder / "trajectories.csv").read_bytes(), result


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    return run_files(crossing_four(), tmp_path_factory.mktemp("serial"), max_time_s=6.0, workers=1)


def test_the_same_run_twice_is_byte_identical(serial, tmp_path):
    again, _ = run_files(crossing_four(), tmp_path, max_time_s=6.0, workers=1)
    assert len(serial[0]) > 1000
    assert again == serial[0]


def test_two_workers_give_the_serial_trajectories(serial, tmp_path):
    parallel, result = run_files(crossing_four(), tmp_path, max_time_s=6.0, workers=2)
    assert parallel == serial[0]
    assert [r.fallbacks for r in result.robots] == [r.fallbacks for r in serial[1].robots]


def test_replans_agree_with_workers(tmp_path):
    """two_routes raises the replan flag: trigger resets and new paths travel to the worker."""
    runs = [run_files(two_routes(), tmp_path / str(w), max_time_s=14.0, workers=w) for w in (1, 2)]
    assert runs[0][1].events, "the scenario should ask the global planner for a new path"
    assert runs[1][0] == runs[0][0]
    assert [(e.t, e.robot, e.used_new) for e in runs[1][1].events] == \
        [(e.t, e.robot, e.used_new) for e in runs[0][1].events]


def test_the_iteration_budget_lifts_the_wall_clock_limit():
    fleet = Fleet(crossing_four(), SimConfig(workers=1))
    assert math.isinf(fleet.robots[0].planner.config.horizon.solve_time_limit_s)
    wall = Fleet(crossing_four(), SimConfig(workers=1, solve_budget="wall"))
    limit = LocalPlannerConfig().horizon.solve_time_limit_s
    assert wall.robots[0].planner.config.horizon.solve_time_limit_s == limit


def test_without_message_delay_the_solves_stay_in_this_process():
    fleet = Fleet(crossing_four(), SimConfig(workers=2, message_delay_periods=0))
    assert fleet.pool.workers == 1
    assert Fleet(crossing_four(), SimConfig(workers=2)).pool.workers == 2


def test_auto_workers_keep_a_few_robots_per_process():
    assert auto_workers(1) == 1
    assert auto_workers(3) == 1
    assert 1 <= auto_workers(100) <= 100


def test_a_planner_error_in_a_worker_names_the_robot():
    pool = PlannerPool(LocalPlannerConfig(), None, ["a", "b"], 2)
    try:
        ref = ReferencePath.from_arrays([[0.0, 0.0], [5.0, 0.0]])
        bad = Request("b", 0.0, np.array([0.0, np.nan, 0.0, 0.0, 0.0]), ref, [])
        with pytest.raises(InvalidState, match="b: odometry has non-finite y"):
            pool.step([Request("a", 0.0, np.zeros(5), ref, []), bad])
        plans = pool.step([Request("b", 0.0, np.zeros(5), ref, [])])  # the worker lives on
        assert plans[0].states.shape[1] == 5
    finally:
        pool.close()


@pytest.mark.parametrize("changes, message", [
    ({"solve_budget": "clock"}, "solve_budget must be one of iterations, wall"),
    ({"workers": -1}, "workers must be >= 0"),
])
def test_bad_settings(changes, message):
    with pytest.raises(ValueError, match=message):
        SimConfig(**changes).validate()
