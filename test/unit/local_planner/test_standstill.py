"""A robot at rest beside a shelf corner, its path turning round it, gets going; one standing
behind a robot parked on its path does not.

From a failed fleet_e2e run (eighth session): r2 stood for 140 s at (13.27, 6.71)
in the warehouse, solving on time, every plan putting its start off by a period.
The path is that run's replanned one (Douglas-Peucker, 5 mm).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ommp_ros1.local_planner import LocalPlanner
from ommp_ros1.local_planner.priority import TrajectoryObstacle
from ommp_ros1.local_planner.reference import ReferencePath
from ommp_ros1.scenario import load_named
from ommp_ros1.scenario_gen import draw
from ommp_ros1.sim.run import shipped_configs

PATH = [[13.263, 6.708], [13.193, 6.771], [13.142, 6.85], [13.105, 6.938], [13.073, 7.076], [13.052, 7.312],
        [13.051, 7.927], [13.061, 8.069], [13.085, 8.16], [13.138, 8.238], [13.241, 8.336], [13.285, 8.351],
        [14.658, 8.407], [16.173, 8.435], [18.162, 8.446], [21.667, 8.443]]
START = [13.265, 6.706, 0.0, 0.0, 2.27]  # at rest, facing north-west; the shelf's corner is at (13.6, 7.1)


@pytest.fixture(scope="module")
def warehouse():
    return load_named("warehouse", 4).map


def _drive(planner, reference, seconds, obstacles=()):
    """Follow each plan for 0.1 s (its first interval) and plan again; the final state."""
    state = np.array(START, dtype=float)
    for k in range(int(round(seconds / 0.1))):
        state = planner.step(0.1 * k, state, reference, (), obstacles).states[1].copy()
    return state


def test_a_robot_at_rest_beside_a_corner_follows_its_path_round_it(config, warehouse):
    cfg = replace(config, model=replace(config.model, robot_radius_m=0.35))
    reference = ReferencePath.from_arrays(PATH)
    state = _drive(LocalPlanner(cfg, warehouse, "r2"), reference, 3.0)
    assert reference.arc_length(state[:2]) > 2.5, state  # it stood (< 0.1 m) before


def test_with_a_hard_obstacle_in_the_way_it_keeps_clear_of_it(config, warehouse):
    """The path-following second solve never takes it closer than d0 (a person stands in the cross-aisle)."""
    cfg = replace(config, model=replace(config.model, robot_radius_m=0.35))
    reference = ReferencePath.from_arrays(PATH)
    times = np.array([0.0, 10.0])
    person = TrajectoryObstacle("person", times, np.array([[13.06, 7.5], [13.06, 7.5]]), 0.3)  # in the cross-aisle
    state = _drive(LocalPlanner(cfg, warehouse, "r2"), reference, 3.0, [person])
    assert np.hypot(*(state[:2] - [13.06, 7.5])) >= 0.35 + 0.3 + cfg.barrier.margin_m - 1e-3


def test_standing_behind_a_parked_robot_in_a_1m_aisle_it_does_not_creep_into_it():
    """The second solve keeps the parked robot's d0: its relaxed retry (d0 scaled to 0) came back as
    a solved plan straight into it (MovingAI-100's creeping collisions, twenty-first session)."""
    shipped = shipped_configs()[1]  # the compiled solver the simulator runs, whose failures did it
    cfg = replace(shipped, model=replace(shipped.model, robot_radius_m=0.35))
    aisle = draw(16.0, 5.0, [(4.0, 0.0, 12.0, 2.0), (4.0, 3.0, 12.0, 5.0)])  # 1 m wide at y 2-3
    parked = TrajectoryObstacle("parked", np.array([0.0, 60.0]), np.array([[8.0, 2.5], [8.0, 2.5]]), 0.35)
    reference = ReferencePath.from_arrays([[7.26, 2.5], [14.5, 2.5]])  # through it; 0.74 m behind it
    planner, state, closest = LocalPlanner(cfg, aisle, "b"), np.array([7.26, 2.5, 0.0, 0.0, 0.0]), np.inf
    for k in range(20):
        plan = planner.step(0.1 * k, state, reference, [parked])
        state = plan.states[1].copy()
        closest = min(closest, float(np.min(np.hypot(*(plan.states[:, :2] - [8.0, 2.5]).T))))
    assert closest >= 0.74 - 1e-3, closest  # it planned through it (0.09 m) before
