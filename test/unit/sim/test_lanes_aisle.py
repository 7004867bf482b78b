"""lanes (opt-in): two robots met head-on in a 2 m aisle each pass on their own right."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ommp_ros1.local_planner import LocalPlannerConfig
from ommp_ros1.sim.config import SimConfig
from ommp_ros1.sim.fleet import Fleet
from ommp_ros1.sim.output import TrajectoryWriter
from .simhelpers import scene

pytestmark = pytest.mark.slow


def test_robots_met_head_on_pass_on_their_right(tmp_path):
    """East-bound ``a`` keeps south of the centre line y = 1 m, west-bound ``b`` north, and they
    pass 0.8 m apart (d0 = 0.75 m); without lanes ``a`` passed on its left in this aisle."""
    aisle = scene("aisle", 14.0, 2.0, [], [("a", (1.0, 1.0, 0.0), (13.0, 1.0, 0.0)),
                                           ("b", (13.0, 1.0, 3.1416), (1.0, 1.0, 3.1416))])
    config = LocalPlannerConfig()
    config = replace(config, lanes=replace(config.lanes, offset_m=0.4))
    writer = TrajectoryWriter(tmp_path / "t.csv", ["a", "b"])
    result = Fleet(aisle, SimConfig(max_time_s=30.0), local_config=config).run(writer)
    writer.close()
    assert result.stop_reason == "all robots arrived"
    assert not result.safety.collisions and not result.safety.obstacle_contacts
    xy = result.samples[:, :, :2]
    passing = int(np.argmin(np.abs(xy[:, 0, 0] - xy[:, 1, 0])))
    assert xy[passing, 0, 1] < 0.7 and xy[passing, 1, 1] > 1.3, xy[passing]
    assert result.safety.min_separation_m > 0.75
