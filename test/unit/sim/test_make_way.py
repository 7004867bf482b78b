"""The make-way rule (``sim/make_way.py``): a robot parked at its goal in a 1 m corridor steps
aside for a robot it shuts in, waits until the way back is clear, and goes back (ROS-free)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ommp_ros1.sim.config import SimConfig
from ommp_ros1.sim.fleet import Fleet
from ommp_ros1.sim.make_way import Away
from ommp_ros1.sim.run import shipped_configs

from .simhelpers import place, scene

CORRIDOR = (4.0, 12.0)  # x range [m] of the 1 m corridor at y 2-3 m, the only way west


def _aisle():
    """``parker`` sits at its goal in the corridor; ``b`` has to go through it, westward."""
    rects = [(CORRIDOR[0], 0.0, CORRIDOR[1], 2.0), (CORRIDOR[0], 3.0, CORRIDOR[1], 5.0)]
    return scene("aisle", 16.0, 5.0, rects, [("b", (14.5, 2.5, math.pi), (1.0, 2.5, math.pi)),
                                             ("parker", (8.0, 2.5, 0.0), (8.0, 2.5, 0.0))])


def _run(make_way: bool):
    return Fleet(_aisle(), SimConfig(max_time_s=60.0, workers=1, make_way=make_way), *shipped_configs()).run(None)


@pytest.mark.slow
def test_a_parked_robot_steps_aside_and_comes_back():
    result = _run(True)
    assert result.stop_reason == "all robots arrived", result.stop_reason
    assert not result.safety.collisions and not result.safety.obstacle_contacts
    assert [e[1:] for e in result.make_way_events] == [("parker", "makes way", "b"), ("parker", "goes back", "b")]
    parker = next(r for r in result.robots if r.id == "parker")
    assert np.hypot(*(parker.xy - (8.0, 2.5))) <= 0.15
    assert parker.arrived_at > next(r.arrived_at for r in result.robots if r.id == "b")  # back after b is through


@pytest.mark.slow
def test_without_the_rule_the_robot_stays_shut_in():
    result = _run(False)
    assert result.stop_reason == "deadlock"
    assert [r["id"] for r in result.deadlock["robots"]] == ["b"]


def _waiting_parker(b_x: float):
    """``parker`` waits at a refuge west of the corridor; ``b`` stands at ``b_x`` heading west."""
    fleet = Fleet(_aisle(), SimConfig(workers=1, make_way=True), *shipped_configs())
    fleet.plan_all()
    parker = place(fleet, "parker", 3.5, 1.0, 0.0)
    parker.waiting = True
    fleet.make_way.away["parker"] = Away({"b"}, (3.5, 1.0), 0.0, waiting=True)
    place(fleet, "b", b_x, 2.5, math.pi)
    return fleet, parker


def test_it_does_not_go_back_into_the_corridor_towards_a_robot_coming_out():
    """b is past parker's goal (x = 8) but still in the corridor: the way back would meet it head-on
    (the first version went back then; the two met in the corridor)."""
    fleet, parker = _waiting_parker(6.0)
    fleet.make_way.step(1.0)
    assert "parker" in fleet.make_way.away and not parker.active


def test_it_goes_back_once_the_corridor_is_clear():
    fleet, parker = _waiting_parker(2.0)
    fleet.make_way.step(1.0)
    assert "parker" not in fleet.make_way.away and parker.active
    assert np.allclose(parker.reference.xy[-1], (8.0, 2.5), atol=0.05)


def test_it_goes_back_after_the_longest_wait_whoever_comes():
    fleet, parker = _waiting_parker(6.0)
    fleet.make_way.step(fleet.config.make_way_max_s + 0.1)
    assert "parker" not in fleet.make_way.away


def test_a_robot_parked_beside_the_way_is_left_alone():
    """In open space the way round a parked robot is barely longer: nobody is sent off its goal."""
    fleet = Fleet(scene("open", 10.0, 6.0, [], [("b", (1.0, 3.0, 0.0), (9.0, 3.0, 0.0)),
                                                ("parker", (5.0, 3.0, 0.0), (5.0, 3.0, 0.0))]),
                  SimConfig(workers=1, make_way=True), *shipped_configs())
    fleet.plan_all()
    fleet.by_id["parker"].arrived_at = 0.0
    b = place(fleet, "b", 4.0, 3.0, 0.0)
    fleet.make_way._clear_way(5.0, b)
    assert not fleet.make_way.away and not fleet.make_way.events


@pytest.mark.parametrize("name", ["make_way_after_s", "make_way_detour_m", "make_way_max_s"])
def test_a_bad_parameter_is_named(name):
    with pytest.raises(ValueError, match=f"{name} must be > 0"):
        SimConfig(**{name: 0.0}).validate()


def _head_on():
    """``high`` (9 m to go, west) and ``low`` (7 m, east) meet head-on in the 1 m corridor."""
    rects = [(CORRIDOR[0], 0.0, CORRIDOR[1], 2.0), (CORRIDOR[0], 3.0, CORRIDOR[1], 5.0)]
    return scene("head_on", 16.0, 5.0, rects, [("high", (10.0, 2.5, math.pi), (1.0, 2.5, math.pi)),
                                               ("low", (7.0, 2.5, 0.0), (14.0, 2.5, 0.0))])


@pytest.mark.slow
@pytest.mark.parametrize("make_way", [True, False])
def test_the_lower_robot_of_a_head_on_pair_backs_out_to_a_refuge(make_way):
    result = Fleet(_head_on(), SimConfig(max_time_s=60.0, workers=1, make_way=make_way), *shipped_configs()).run(None)
    if not make_way:  # the paper's rule alone: both stand in the corridor until the run stops
        assert result.stop_reason == "deadlock"
        return
    assert result.stop_reason == "all robots arrived", result.stop_reason
    assert not result.safety.collisions and not result.safety.obstacle_contacts
    assert [e[1:] for e in result.make_way_events] == [("low", "makes way", "high"), ("low", "goes back", "high")]


def test_the_run_goes_on_while_a_robot_waits_at_its_refuge():
    """MovingAI-100 stopped as "every planned robot arrived" with a29 waiting: the last robot it made
    way for had arrived, and its way back was due to be searched in the next period."""
    fleet, parker = _waiting_parker(2.0)
    fleet.by_id["b"].arrived_at = 0.5
    fleet.make_way.away["parker"].retry_at = 10.0
    assert fleet._solve_period() == ("", None)
    fleet.now = 10.0
    fleet._solve_period()
    assert parker.active
