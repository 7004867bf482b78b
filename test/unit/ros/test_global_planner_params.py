"""The global planner node's numeric parameters: refused by name before anything starts."""
from __future__ import annotations

import pytest

from ommp_ros1.errors import OmmpError


@pytest.fixture(scope="module")
def number_param(msgs):
    from ommp_ros1.ros import global_planner_node  # needs the package's generated messages
    return global_planner_node.number_param


def test_numbers_pass_as_floats(number_param):
    assert number_param("~v_ref", 0.5, positive=True) == 0.5
    assert number_param("~rebroadcast_rate", 0) == 0.0
    assert number_param("~neighbour_rate", "10") == 10.0  # rosparam strings that are numbers


@pytest.mark.parametrize("name, value, positive", [
    ("~unresponsive_margin", -0.1, False),
    ("~neighbour_rate", 0.0, True),  # a timer period of 1 / 0
    ("~state_timeout", "soon", True),
    ("~v_ref", float("nan"), True),
    ("~rebroadcast_rate", None, False),
])
def test_bad_numbers_name_the_parameter(number_param, name, value, positive):
    with pytest.raises(OmmpError, match=f"global_planner: {name} must be a number"):
        number_param(name, value, positive=positive)
