"""Message conversions (needs Debian's rospy and message packages, but no master)."""
from __future__ import annotations

import math

import numpy as np
import pytest

rospy = pytest.importorskip("rospy")

from ommp_ros1.errors import MapError  # noqa: E402
from ommp_ros1.geometry import Pose2D  # noqa: E402
from ommp_ros1.gridmap import GridMap  # noqa: E402
from ommp_ros1.ros.conversions import (grid_to_msg, msg_to_grid, msg_to_pose,  # noqa: E402
                                       pose_to_msg, quaternion_to_yaw, yaw_to_quaternion)


def test_grid_round_trip_keeps_rows_and_origin():
    data = np.zeros((3, 4), np.int8)
    data[0, 1], data[2, 3] = 100, -1
    grid = GridMap(data, 0.05, origin=(-1.0, 2.0, 0.3))
    msg = grid_to_msg(grid, "map", rospy.Time(12))
    assert (msg.info.width, msg.info.height) == (4, 3)
    assert msg.data[1] == 100 and msg.data[2 * 4 + 3] == -1  # row-major from the lowest row
    back = msg_to_grid(msg)
    np.testing.assert_array_equal(back.data, data)
    assert back.origin == pytest.approx(grid.origin)


@pytest.mark.parametrize("change, words", [
    (lambda m: setattr(m, "data", list(m.data)[:-1]), "a 4 x 3 grid needs 12 cells, got 11"),
    (lambda m: setattr(m.info, "resolution", 0.0), "resolution must be positive"),
    (lambda m: (setattr(m.info, "width", 0), setattr(m.info, "height", 0), setattr(m, "data", [])),
     "non-empty"),
])
def test_a_corrupt_grid_is_a_map_error_naming_its_topic(change, words):
    msg = grid_to_msg(GridMap(np.zeros((3, 4), np.int8), 0.05), "map", rospy.Time(0))
    change(msg)
    with pytest.raises(MapError, match=words) as err:
        msg_to_grid(msg, "/fleet/map")
    assert str(err.value).startswith("/fleet/map: ")


@pytest.mark.parametrize("yaw", [0.0, 1.0, -2.5, math.pi - 1e-9])
def test_yaw_round_trip(yaw):
    assert quaternion_to_yaw(yaw_to_quaternion(yaw)) == pytest.approx(yaw)
    assert msg_to_pose(pose_to_msg(Pose2D(1.0, 2.0, yaw))) == pytest.approx((1.0, 2.0, yaw))
