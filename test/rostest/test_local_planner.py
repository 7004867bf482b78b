#!/usr/bin/env python3
"""rostest: local_planner follows a path in closed loop and stops safely on stale odometry."""
import math
import threading
import unittest

import numpy as np
import rospy
import rostest
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from ommp_ros1.msg import LocalTrajectory, RobotState, WeightedPath, WheelCommand

from ommp_ros1.local_planner.config import ModelConfig
from ommp_ros1.local_planner.model import simulate

INITIAL = (1.0, 2.0, 0.0)  # the node's ~initial_pose: map -> r0/odom
GOAL = (4.0, 2.0)


class Plant:
    """Wheel speeds follow the commands; odometry in r0/odom at 100 Hz while ``running``."""

    def __init__(self):
        self.model = ModelConfig()
        self.state = np.zeros(5)  # in the odom frame
        self.cmd = (0.0, 0.0)
        self.cmd_times = []
        self.running = True
        self.lock = threading.Lock()
        self.pub = rospy.Publisher("odom", Odometry, queue_size=1)
        rospy.Subscriber("wheel_cmd", WheelCommand, self.on_cmd, queue_size=10)
        rospy.Timer(rospy.Duration(0.01), self.tick)

    def on_cmd(self, msg):
        with self.lock:
            self.cmd = (msg.v_right, msg.v_left)
            self.cmd_times.append(rospy.get_time())

    def tick(self, _event):
        with self.lock:
            self.state = simulate(self.state, self.cmd[0], self.cmd[1], 0.01, self.model)
            q = self.state.copy()
        if not self.running:
            return
        msg = Odometry()
        msg.header.stamp = rospy.Time.now()
        msg.pose.pose.position.x, msg.pose.pose.position.y = q[0], q[1]
        msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = math.sin(q[4] / 2), math.cos(q[4] / 2)
        msg.twist.twist.linear.x = 0.5 * (q[2] + q[3])
        msg.twist.twist.angular.z = (q[2] - q[3]) / self.model.axle_track_m
        self.pub.publish(msg)

    def map_xy(self):
        with self.lock:
            return self.state[0] + INITIAL[0], self.state[1] + INITIAL[1]


def straight_path():
    msg = WeightedPath(robot_id="r0", revision=1)
    msg.header.frame_id = msg.path.header.frame_id = "map"
    xs = np.linspace(INITIAL[0], GOAL[0], 61)
    for x in xs:
        ps = PoseStamped()
        ps.pose.position.x, ps.pose.position.y, ps.pose.orientation.w = x, GOAL[1], 1.0
        msg.path.poses.append(ps)
    msg.weight = list(GOAL[0] - xs)
    msg.curvature = [0.0] * len(xs)
    return msg


class LocalPlannerNodeTest(unittest.TestCase):
    def test_drive_then_stale_odometry(self):
        states = []
        rospy.Subscriber("state", RobotState, states.append, queue_size=100)
        plant = Plant()
        path_pub = rospy.Publisher("weighted_path", WeightedPath, queue_size=1, latch=True)
        path_pub.publish(straight_path())
        traj = rospy.wait_for_message("local_trajectory", LocalTrajectory, timeout=60.0)
        self.assertEqual(traj.robot_id, "r0")
        self.assertEqual(len(traj.points), 16)
        deadline = rospy.get_time() + 30.0
        while rospy.get_time() < deadline and not (states and states[-1].status == RobotState.ARRIVED):
            rospy.sleep(0.1)
        x, y = plant.map_xy()
        self.assertLess(math.hypot(x - GOAL[0], y - GOAL[1]), 0.1)
        self.assertEqual(states[-1].status, RobotState.ARRIVED)
        with plant.lock:
            recent = [t for t in plant.cmd_times if t > rospy.get_time() - 2.0]
        self.assertGreater(len(recent), 100)  # 200 Hz nominal: a loaded machine may drop some
        # Odometry stops: the node brakes (already at rest) and says why.
        plant.running = False
        rospy.sleep(1.5)
        stopped = [s for s in states[-10:] if s.status == RobotState.STOPPED]
        self.assertTrue(stopped and "odometry stale" in stopped[-1].message)
        self.assertEqual(plant.cmd, (0.0, 0.0))


if __name__ == "__main__":
    rospy.init_node("test_local_planner")
    rostest.rosrun("ommp_ros1", "test_local_planner", LocalPlannerNodeTest)
