"""global_planner_node.request_problem: a bad replan request is named, not served."""
from __future__ import annotations

import math

import pytest

FLEET = ["r0", "r1"]


@pytest.fixture(scope="module")
def node(msgs):
    from ommp_ros1.ros import global_planner_node
    return global_planner_node


def _request(msgs, **fields):
    msg = msgs.ReplanRequest(robot_id="r1", **fields)
    msg.header.frame_id = "map"
    return msg


def test_a_good_request_has_no_problem(msgs, node):
    assert node.request_problem(_request(msgs, max_pace=0.0), "r1", FLEET, "map") == ""
    assert node.request_problem(_request(msgs, max_pace=0.07), "r1", FLEET, "map") == ""


@pytest.mark.parametrize("pace", [math.nan, math.inf, -0.1])
def test_a_pace_bound_that_is_not_a_pace_names_the_robot(msgs, node, pace):
    problem = node.request_problem(_request(msgs, max_pace=pace), "r1", FLEET, "map")
    assert problem.startswith("robot r1: replan request with max_pace") and "finite pace >= 0" in problem


def test_another_robots_name_and_a_wrong_frame_are_named(msgs, node):
    on_r0 = node.request_problem(_request(msgs), "r0", FLEET, "map")  # r1's request on r0's topic
    assert on_r0 == "replan request on r0/replan_request names robot 'r1' (a robot of this fleet), not r0"
    wrong = _request(msgs)
    wrong.header.frame_id = "odom"
    assert node.request_problem(wrong, "r1", FLEET, "map") == \
        "robot r1: replan request in frame 'odom', expected 'map'"
