#!/usr/bin/env python3
"""rostest: two fleets with the same robot ids on one master and one CAN bus do not mix."""
import math
import unittest

import rospy
import rostest
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry

from ommp_ros1.msg import WeightedPath, WheelCommand

FLEETS, IDS = ("/fa/", "/fb/"), ("r0", "r1")


class TwoFleetsTest(unittest.TestCase):
    def setUp(self):
        self.poses = {}
        self.subs = [rospy.Subscriber(f"{ns}{rid}/true_pose", PoseStamped, self._store, f"{ns}{rid}")
                     for ns in FLEETS for rid in IDS]

    def _store(self, msg, key):
        self.poses[key] = (msg.pose.position.x, msg.pose.position.y)

    def test_each_fleet_has_its_own_planner_and_paths(self):
        for ns in FLEETS:
            for rid in IDS:
                msg = rospy.wait_for_message(f"{ns}{rid}/weighted_path", WeightedPath, timeout=60.0)
                self.assertEqual(msg.robot_id, rid)
                self.assertGreater(len(msg.path.poses), 10)

    def test_a_wheel_command_moves_only_its_own_base(self):
        for ns in FLEETS:
            rospy.wait_for_message(f"{ns}r0/odom", Odometry, timeout=60.0)  # driver and base talk
        deadline = rospy.Time.now() + rospy.Duration(30.0)
        while len(self.poses) < 4 and rospy.Time.now() < deadline:
            rospy.sleep(0.1)
        before = dict(self.poses)
        self.assertEqual(len(before), 4, f"true poses seen: {sorted(before)}")
        pub = rospy.Publisher("/fa/r0/wheel_cmd", WheelCommand, queue_size=1)
        rate, end = rospy.Rate(50), rospy.Time.now() + rospy.Duration(3.0)
        while rospy.Time.now() < end:
            msg = WheelCommand(v_right=0.4, v_left=0.4)
            msg.header.stamp = rospy.Time.now()
            pub.publish(msg)
            rate.sleep()
        rospy.sleep(0.5)
        moved = {k: math.dist(before[k], self.poses[k]) for k in before}
        self.assertGreater(moved["/fa/r0"], 0.5, moved)
        for other in ("/fa/r1", "/fb/r0", "/fb/r1"):
            self.assertLess(moved[other], 0.01, moved)


if __name__ == "__main__":
    rospy.init_node("test_fleet_two_fleets")
    rostest.rosrun("ommp_ros1", "test_fleet_two_fleets", TwoFleetsTest)
