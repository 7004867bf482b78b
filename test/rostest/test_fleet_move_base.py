#!/usr/bin/env python3
"""rostest: r0's move_base action succeeds on arrival, aborts an impossible goal, preempts."""
import threading
import unittest

import actionlib
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from std_msgs.msg import Float64

from ommp_ros1.msg import RobotState, WeightedPath


class FakeRobot:
    """r0's state, as its local planner would publish it, at 10 Hz."""

    def __init__(self):
        self.lock = threading.Lock()
        self.x, self.y, self.status, self.weight = 3.0, 5.0, RobotState.MOVING, 15.5
        self.pub = rospy.Publisher("r0/state", RobotState, queue_size=2)
        self.timer = rospy.Timer(rospy.Duration(0.1), self._publish)

    def set(self, **kw):
        with self.lock:
            for key, value in kw.items():
                setattr(self, key, value)

    def _publish(self, _event):
        with self.lock:
            msg = RobotState(robot_id="r0", weight=self.weight, status=self.status)
            msg.header.stamp = rospy.Time.now()
            msg.header.frame_id = "map"
            msg.pose.x, msg.pose.y = self.x, self.y
        self.pub.publish(msg)


def goal_at(x, y, frame="map"):
    goal = MoveBaseGoal()
    goal.target_pose.header.frame_id = frame
    goal.target_pose.pose.position.x, goal.target_pose.pose.position.y = x, y
    goal.target_pose.pose.orientation.w = 1.0
    return goal


class MoveBaseTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.robot = FakeRobot()
        cls.client = actionlib.SimpleActionClient("r0/move_base", MoveBaseAction)
        assert cls.client.wait_for_server(rospy.Duration(30.0)), "no r0/move_base server"
        rospy.wait_for_message("r0/weighted_path", WeightedPath, timeout=60.0)  # planned at start
        cls.goals = []
        rospy.Subscriber("r0/goal", PoseStamped, cls.goals.append)
        cls.remaining = []
        rospy.Subscriber("r0/move_base/remaining_distance", Float64, cls.remaining.append)

    def test_1_goal_succeeds_on_arrival_with_feedback(self):
        feedback = []
        self.robot.set(status=RobotState.MOVING, weight=7.0)
        self.client.send_goal(goal_at(10.0, 5.0), feedback_cb=feedback.append)
        path = self._path_ending_at(10.0, 5.0)
        self.assertIsNotNone(path, "the planner never took the goal")
        rospy.sleep(0.5)
        self.assertEqual(self.client.get_state(), GoalStatus.ACTIVE)  # not arrived yet
        self.assertTrue(feedback and abs(feedback[-1].base_position.pose.position.x - 3.0) < 1e-6)
        self.assertTrue(self.remaining and self.remaining[-1].data == 7.0)
        self.robot.set(x=10.0, y=5.0, status=RobotState.ARRIVED, weight=0.0)
        self.assertTrue(self.client.wait_for_result(rospy.Duration(10.0)))
        self.assertEqual(self.client.get_state(), GoalStatus.SUCCEEDED)

    def test_2_impossible_goal_is_aborted_and_the_old_goal_kept(self):
        self.robot.set(x=3.0, y=5.0, status=RobotState.MOVING)
        self.client.send_goal(goal_at(10.0, 2.0))  # inside the passage's wall
        self.assertTrue(self.client.wait_for_result(rospy.Duration(30.0)))
        self.assertEqual(self.client.get_state(), GoalStatus.ABORTED)
        text = self.client.get_goal_status_text()
        self.assertIn("r0", text)
        self.assertIn("keeps its previous goal", text)
        latest = rospy.wait_for_message("r0/weighted_path", WeightedPath, timeout=10.0)
        end = latest.path.poses[-1].pose.position
        self.assertAlmostEqual(end.x, 10.0, delta=0.3)  # still the goal of test 1

    def test_3_cancel_preempts_and_holds_the_robot(self):
        self.robot.set(x=4.0, y=5.0, status=RobotState.MOVING)
        self.client.send_goal(goal_at(15.0, 5.0))
        rospy.sleep(1.0)
        del self.goals[:]
        self.client.cancel_goal()
        self.assertTrue(self.client.wait_for_result(rospy.Duration(10.0)))
        self.assertEqual(self.client.get_state(), GoalStatus.PREEMPTED)
        rospy.sleep(0.5)
        self.assertTrue(self.goals, "no hold goal sent on cancel")
        self.assertAlmostEqual(self.goals[-1].pose.position.x, 4.0)

    def test_4_goal_in_another_frame_is_aborted(self):
        self.client.send_goal(goal_at(5.0, 5.0, frame="r0/odom"))
        self.assertTrue(self.client.wait_for_result(rospy.Duration(10.0)))
        self.assertEqual(self.client.get_state(), GoalStatus.ABORTED)
        self.assertIn("'r0/odom'", self.client.get_goal_status_text())

    def _path_ending_at(self, x, y, timeout=30.0):
        deadline = rospy.Time.now() + rospy.Duration(timeout)
        while rospy.Time.now() < deadline:
            msg = rospy.wait_for_message("r0/weighted_path", WeightedPath, timeout=timeout)
            end = msg.path.poses[-1].pose.position if msg.path.poses else None
            if end is not None and abs(end.x - x) < 0.3 and abs(end.y - y) < 0.3:
                return msg
        return None


if __name__ == "__main__":
    rospy.init_node("test_fleet_move_base")
    rostest.rosrun("ommp_ros1", "test_fleet_move_base", MoveBaseTest)
