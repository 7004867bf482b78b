"""fake_fleet: a bad robot entry is reported by what is wrong with it, before any bus is opened."""
from __future__ import annotations

import pytest

pytest.importorskip("rospy")

from ommp_ros1.errors import ConfigError  # noqa: E402

BUS = {"interface": "socketcand", "host": "127.0.0.1", "port": 1}  # never reached


@pytest.fixture
def start_base(msgs):
    """The node's per-robot start (the node module needs the generated messages)."""
    from ommp_ros1.ros.fake_fleet_node import _start_base
    return _start_base


@pytest.mark.parametrize("entry", [{"x": 1.0}, {"id": ""}, "r0"])
def test_an_entry_without_an_id_is_named(start_base, entry):
    with pytest.raises(ConfigError, match="each entry needs an id, got"):
        start_base(entry, BUS, {}, "map", 0.1)


def test_a_bad_base_setting_names_the_robot(start_base):
    with pytest.raises(ConfigError, match=r"robot r3"):
        start_base({"id": "r3", "x": 1.0}, BUS, {"no_such_setting": 1}, "map", 0.1)
