#!/usr/bin/env python3
"""rostest: the grid map_node latches on ``map`` equals the map file loaded by the core."""
import unittest

import numpy as np
import rospy
import rostest
from nav_msgs.msg import MapMetaData, OccupancyGrid

from ommp_ros1.mapfile import load_map


class MapNodeTest(unittest.TestCase):
    def test_grid_matches_file(self):
        grid = load_map(rospy.get_param("~map"))
        msg = rospy.wait_for_message("map", OccupancyGrid, timeout=30.0)
        self.assertEqual(msg.header.frame_id, "map")
        self.assertEqual((msg.info.width, msg.info.height), (grid.width, grid.height))
        self.assertAlmostEqual(msg.info.resolution, grid.resolution, places=6)
        self.assertAlmostEqual(msg.info.origin.position.x, grid.origin[0])
        self.assertAlmostEqual(msg.info.origin.position.y, grid.origin[1])
        data = np.asarray(msg.data, dtype=np.int8).reshape(msg.info.height, msg.info.width)
        np.testing.assert_array_equal(data, grid.data)
        # The queuing map's passage must be free and its walls occupied (row 0 = lowest y).
        row, col = (int(v) for v in grid.world_to_cell(10.0, 5.0))
        self.assertEqual(data[row, col], 0)
        row, col = (int(v) for v in grid.world_to_cell(10.0, 2.0))
        self.assertEqual(data[row, col], 100)

    def test_metadata_latched(self):
        info = rospy.wait_for_message("map_metadata", MapMetaData, timeout=30.0)
        self.assertGreater(info.width, 0)


if __name__ == "__main__":
    rospy.init_node("test_map_node")
    rostest.rosrun("ommp_ros1", "test_map_node", MapNodeTest)
