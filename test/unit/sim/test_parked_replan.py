"""A robot parked at its goal is a closed disc in the others' replans, a little wider than two radii."""
from __future__ import annotations

import numpy as np
import pytest

from ommp_ros1.sim.config import SimConfig
from ommp_ros1.sim.fleet import Fleet
from .simhelpers import scene


def test_a_replan_closes_a_disc_round_a_parked_robot():
    """``parker`` arrives at once (its goal is its start); ``low``'s path runs through it. A penalised
    region let a new path pass under d0 (random-16: 0.48 m), where low's NLP stood beside it; the
    closed disc (two radii + parked_margin_m, 0.15 m) keeps the new path outside it."""
    scenario = scene("parked", 10.0, 4.0, [], [("low", (1.0, 2.0, 0.0), (9.0, 2.0, 0.0)),
                                                ("parker", (5.0, 2.0, 0.0), (5.0, 2.0, 0.0))])
    fleet = Fleet(scenario, SimConfig(max_time_s=0.2, replan=False))
    fleet.run(None)
    assert fleet.by_id["parker"].arrived_at is not None and fleet.by_id["low"].active
    asked, replan = [], fleet.global_planner.replan
    fleet.global_planner.replan = lambda *a, **k: asked.append((k, replan(*a, **k))) or asked[-1][1]
    fleet._replan(fleet.by_id["low"], "test", fleet._history[-1])
    assert fleet.events[-1].error == ""
    kwargs, path = asked[0]
    radius = 2 * scenario.robot_radius + 0.15
    assert np.allclose(kwargs["closed_xy"], [[5.0, 2.0]]) and kwargs["closed_radius_m"] == pytest.approx(radius)
    gap = float(np.min(np.hypot(*(path.xy - [5.0, 2.0]).T)))
    assert gap > radius, gap


def test_a_margin_that_is_not_positive_is_named():
    with pytest.raises(ValueError, match="parked_margin_m must be > 0"):
        SimConfig(parked_margin_m=-0.1).validate()
