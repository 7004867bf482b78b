#!/usr/bin/env python3
"""rostest: before its map's NLP is ready the local planner sends no wheel command and says why;
a corrupt map is named and does not end the node; a good map then lets it drive."""
import math
import unittest

import numpy as np
import rospy
import rostest
from nav_msgs.msg import OccupancyGrid
from ommp_ros1.msg import RobotState, WeightedPath

from ommp_ros1.gridmap import GridMap
from ommp_ros1.ros.conversions import grid_to_msg
from test_local_planner import GOAL, Plant, straight_path


class LocalPlannerMapTest(unittest.TestCase):
    def setUp(self):
        self.states = []
        rospy.Subscriber("state", RobotState, self.states.append, queue_size=100)
        self.plant = Plant()
        self.path_pub = rospy.Publisher("weighted_path", WeightedPath, queue_size=1, latch=True)
        self.map_pub = rospy.Publisher("/map", OccupancyGrid, queue_size=1, latch=True)

    def wait_for_state(self, words, timeout):
        deadline = rospy.get_time() + timeout
        while rospy.get_time() < deadline:
            if self.states and words in self.states[-1].message:
                return self.states[-1]
            rospy.sleep(0.05)
        self.fail(f"no state saying {words!r} in {timeout} s; last: "
                  f"{self.states[-1].message if self.states else 'none'}")

    def test_no_commands_until_the_map_is_ready(self):
        self.path_pub.publish(straight_path())
        self.wait_for_state("waiting for /map", 30.0)
        rospy.sleep(1.0)
        self.assertEqual(self.plant.cmd_times, [])

        grid = grid_to_msg(GridMap(np.zeros((60, 80), np.int8), 0.1), "map", rospy.Time.now())
        corrupt = grid_to_msg(GridMap(np.zeros((60, 80), np.int8), 0.1), "map", rospy.Time.now())
        corrupt.data = corrupt.data[:-5]
        self.map_pub.publish(corrupt)
        state = self.wait_for_state("unusable", 30.0)
        self.assertIn("/map: a 80 x 60 grid needs 4800 cells, got 4795", state.message)
        self.assertEqual(state.status, RobotState.STOPPED)
        rospy.sleep(0.5)
        self.assertEqual(self.plant.cmd_times, [])

        self.map_pub.publish(grid)
        deadline = rospy.get_time() + 60.0
        while rospy.get_time() < deadline and not (self.states and self.states[-1].status == RobotState.ARRIVED):
            rospy.sleep(0.1)
        x, y = self.plant.map_xy()
        self.assertLess(math.hypot(x - GOAL[0], y - GOAL[1]), 0.1)
        self.assertEqual(self.states[-1].status, RobotState.ARRIVED)
        self.assertGreater(len(self.plant.cmd_times), 100)


if __name__ == "__main__":
    rospy.init_node("test_local_planner_map")
    rostest.rosrun("ommp_ros1", "test_local_planner_map", LocalPlannerMapTest)
