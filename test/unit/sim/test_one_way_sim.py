"""One-way corridors closed loop: two robots that would meet head-on in a 1 m corridor
each take a corridor of their own direction and never meet (ROS-free, slow). Without the
rule the same run ends in a deadlock (shipped parameters, penalty-mode replans)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ommp_ros1.global_planner import GlobalPlannerConfig, OneWayConfig
from ommp_ros1.sim.config import SimConfig
from ommp_ros1.sim.fleet import Fleet
from ommp_ros1.sim.output import TrajectoryWriter

from .simhelpers import two_routes

pytestmark = pytest.mark.slow


def test_head_on_robots_take_the_corridors_of_their_directions(tmp_path):
    scenario = two_routes()  # 1 m corridors at y 2-3 m and 5-6 m between x 4 and 10 m
    config = replace(GlobalPlannerConfig(), one_way=OneWayConfig(enabled=True))
    fleet = Fleet(scenario, SimConfig(max_time_s=30.0, workers=1), config)
    assert fleet.global_planner.one_way is not None
    writer = TrajectoryWriter(tmp_path / "trajectories.csv", [r.id for r in scenario.robots])
    result = fleet.run(writer)  # with a writer, the run keeps its samples
    writer.close()
    assert result.stop_reason == "all robots arrived", result.stop_reason
    assert not result.safety.collisions and not result.safety.obstacle_contacts
    ids = [r.id for r in result.robots]
    x, y = (result.samples[:, :, k] for k in (0, 1))
    between = (x > 4.2) & (x < 9.8)  # inside the corridors' length
    low, high = ids.index("low"), ids.index("high")
    assert (y[between[:, low], low] < 3.0).all()  # eastbound: the southern corridor
    assert (y[between[:, high], high] > 5.0).all()  # westbound: the northern one
    both_inside = between[:, low] & between[:, high]
    assert not (both_inside & (np.abs(y[:, low] - y[:, high]) < 1.0)).any()  # never in one corridor
