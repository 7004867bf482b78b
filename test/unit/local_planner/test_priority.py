"""Hierarchical priority: larger remaining length first, ties by id, hysteresis."""
from __future__ import annotations

import numpy as np
import pytest

from ommp_ros1.errors import InvalidState
from ommp_ros1.local_planner.priority import (PriorityMemory, TrajectoryObstacle, outranks,
                                              planning_order)


def test_larger_weight_outranks():
    assert outranks("b", 10.0, "a", 5.0)
    assert not outranks("b", 5.0, "a", 10.0)


def test_ties_break_by_id_and_both_sides_agree():
    assert outranks("a", 5.0, "b", 5.0) and not outranks("b", 5.0, "a", 5.0)
    assert outranks("a", 5.2, "b", 5.0, tie_band_m=0.5) != outranks("b", 5.0, "a", 5.2, tie_band_m=0.5)


def test_foreign_things_always_outrank():
    assert outranks("person", None, "a", 100.0)


def test_planning_order_is_deterministic():
    assert planning_order({"c": 3.0, "a": 5.0, "b": 5.0}) == ["a", "b", "c"]


def test_memory_keeps_the_order_within_the_hysteresis():
    mem = PriorityMemory("b", 1.0)
    assert mem.outranks("a", 5.0, 5.0)  # tie: "a" first
    assert mem.outranks("a", 4.5, 5.0)  # "a" fell behind by less than 1 m: still first
    assert not mem.outranks("a", 3.5, 5.0)  # by more: the order flips
    assert not mem.outranks("a", 4.5, 5.0)  # and stays flipped within the band


def test_same_id_is_an_error():
    with pytest.raises(InvalidState, match="own id 'a'"):
        outranks("a", 1.0, "a", 1.0)


def test_obstacle_rejects_bad_radius():
    with pytest.raises(InvalidState, match="obstacle forklift: radius"):
        TrajectoryObstacle("forklift", np.array([0.0]), np.zeros((1, 2)), float("nan"))
