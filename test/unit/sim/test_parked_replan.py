"""A robot parked at its goal is a closed disc in the others' replans, with room to track past it."""
from __future__ import annotations

import numpy as np

from ommp_ros1.sim.config import SimConfig
from ommp_ros1.sim.fleet import Fleet
from .simhelpers import scene


def test_a_replan_closes_a_disc_round_a_parked_robot_wider_than_two_radii():
    """``parker`` arrives at once (its goal is its start); ``low``'s path runs through it. The new
    path must pass it well beyond d0 (two radii + margin), or low's NLP stands beside it."""
    scenario = scene("parked", 10.0, 4.0, [], [("low", (1.0, 2.0, 0.0), (9.0, 2.0, 0.0)),
                                                ("parker", (5.0, 2.0, 0.0), (5.0, 2.0, 0.0))])
    fleet = Fleet(scenario, SimConfig(max_time_s=0.2, replan=False))
    fleet.run(None)
    assert fleet.by_id["parker"].arrived_at is not None and fleet.by_id["low"].active
    planned, replan = [], fleet.global_planner.replan
    fleet.global_planner.replan = lambda *a, **k: planned.append(replan(*a, **k)) or planned[-1]
    fleet._replan(fleet.by_id["low"], "test", fleet._history[-1])
    assert fleet.events[-1].error == ""
    gap = float(np.min(np.hypot(*(planned[0].xy - [5.0, 2.0]).T)))
    assert gap > 2 * scenario.robot_radius + 0.05 + 0.2, gap  # d0 + 0.2 m (a penalised region: 0.88 m)
