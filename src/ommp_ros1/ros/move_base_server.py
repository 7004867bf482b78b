"""``move_base_server``: one robot's ``move_base`` action, for navigation-stack task managers.

A goal (move_base_msgs/MoveBaseGoal, frame ``map``) is forwarded as a
PoseStamped on ``goal`` to the global planner. The goal counts as accepted by
the planner once a new ``weighted_path`` revision ends at it. Then:

* succeeded when ``state.status`` is ARRIVED (after the acceptance);
* aborted when ``planner_status`` reports a failure after the goal was sent
  (an impossible goal: the planner keeps the robot's previous goal and path,
  and the result text says so), or when the robot reports FAILED;
* preempted on cancel (the robot is then sent its current pose, so it holds
  there) or by a newer goal (which simply replaces it).

Feedback is the robot's pose (``base_position``, from ``state``). MoveBaseFeedback
has no distance field, so the remaining distance (``state.weight`` [m]) is
published alongside on ``move_base/remaining_distance`` (std_msgs/Float64).

Parameters:
    ~frame_id (str, "map"): the only goal frame accepted (no tf lookups).
    ~goal_tolerance_m (float, 0.3): how close the new path's end must be to the goal [m].
    ~rate_hz (float, 10): feedback rate [Hz].
Subscribes: state (ommp_ros1/RobotState), weighted_path (ommp_ros1/WeightedPath),
    planner_status (ommp_ros1/PlannerStatus).
Publishes: goal (geometry_msgs/PoseStamped), move_base/remaining_distance (std_msgs/Float64).
Action: move_base (move_base_msgs/MoveBaseAction).
"""
from __future__ import annotations

import math
import threading
from typing import Optional, Tuple

import actionlib
import rospy
from geometry_msgs.msg import PoseStamped
from move_base_msgs.msg import MoveBaseAction, MoveBaseFeedback, MoveBaseResult
from std_msgs.msg import Float64

from ommp_ros1.msg import PlannerStatus, RobotState, WeightedPath

from . import logbridge
from .conversions import yaw_to_quaternion

RUNNING, SUCCEEDED, ABORTED = "running", "succeeded", "aborted"


class GoalTracker:
    """Decides a goal's outcome from the robot's messages (no ROS I/O; thread-safe).

    Args:
        robot_id: the robot, for messages.
        tolerance_m: how close a new path's end must be to the goal to count as accepted [m].
    """

    def __init__(self, robot_id: str, tolerance_m: float) -> None:
        self.robot_id, self.tolerance_m = robot_id, tolerance_m
        self.lock = threading.Lock()
        self.state: Optional[RobotState] = None
        self.revision: Optional[int] = None
        self.base_revision: Optional[int] = None
        self.goal: Optional[Tuple[float, float]] = None
        self.sent = rospy.Time(0)
        self.accepted = False
        self.verdict, self.text = RUNNING, ""

    def start(self, x: float, y: float, sent: rospy.Time) -> None:
        """A new goal at (x, y) [m] was sent at ``sent``."""
        with self.lock:
            self.goal, self.sent = (x, y), sent
            self.base_revision = self.revision
            self.accepted, self.verdict, self.text = False, RUNNING, ""

    def on_state(self, msg: RobotState) -> None:
        """Record the state; ARRIVED or FAILED after acceptance ends the goal.

        Success needs ARRIVED within the tolerance of the goal, after the planner
        took the goal (or, for a goal where the robot already stands and which
        needs no new path, stamped after the goal was sent).
        """
        with self.lock:
            self.state = msg
            if self.goal is None or self.verdict != RUNNING:
                return
            there = math.hypot(msg.pose.x - self.goal[0], msg.pose.y - self.goal[1]) <= self.tolerance_m
            # ARRIVED far from the goal is the previous goal's state, not yet updated.
            if msg.status == RobotState.ARRIVED and there and (self.accepted or msg.header.stamp > self.sent):
                self.verdict, self.text = SUCCEEDED, f"{self.robot_id} arrived"
            elif msg.status == RobotState.FAILED and self.accepted:
                self.verdict = ABORTED
                self.text = f"{self.robot_id} failed: {msg.message or 'no reason given'}"

    def on_path(self, msg: WeightedPath) -> None:
        """A new path revision ending at the goal means the planner took it."""
        with self.lock:
            fresh = self.goal is not None and msg.revision != self.base_revision
            self.revision = msg.revision
            if not fresh or self.accepted or not msg.path.poses:
                return
            end = msg.path.poses[-1].pose.position
            if math.hypot(end.x - self.goal[0], end.y - self.goal[1]) <= self.tolerance_m:
                self.accepted = True

    def on_status(self, msg: PlannerStatus) -> None:
        """A planning failure reported after the goal was sent aborts it."""
        with self.lock:
            if self.goal is None or self.verdict != RUNNING or self.accepted:
                return
            if msg.code in (PlannerStatus.OK, PlannerStatus.REPLAN_REJECTED):
                return
            if msg.header.stamp != rospy.Time(0) and msg.header.stamp < self.sent:
                return  # about an earlier request
            self.verdict = ABORTED
            self.text = (f"{self.robot_id}: goal ({self.goal[0]:.2f}, {self.goal[1]:.2f}) rejected by "
                         f"the global planner (code {msg.code}): {msg.message}; the robot keeps its "
                         f"previous goal")

    def outcome(self) -> Tuple[str, str]:
        """(verdict, text) of the current goal."""
        with self.lock:
            return self.verdict, self.text


class MoveBaseServer:
    """The action server and its topics for the robot of this namespace."""

    def __init__(self) -> None:
        self.robot_id = rospy.get_namespace().strip("/").split("/")[-1] or "robot"
        self.frame_id = rospy.get_param("~frame_id", "map")
        self.period = 1.0 / float(rospy.get_param("~rate_hz", 10.0))
        self.tracker = GoalTracker(self.robot_id, float(rospy.get_param("~goal_tolerance_m", 0.3)))
        self.goal_pub = rospy.Publisher("goal", PoseStamped, queue_size=2)
        self.remaining_pub = rospy.Publisher("move_base/remaining_distance", Float64, queue_size=2)
        self.subs = [rospy.Subscriber("state", RobotState, self.tracker.on_state, queue_size=2),
                     rospy.Subscriber("weighted_path", WeightedPath, self.tracker.on_path, queue_size=2),
                     rospy.Subscriber("planner_status", PlannerStatus, self.tracker.on_status,
                                      queue_size=5)]
        self.server = actionlib.SimpleActionServer("move_base", MoveBaseAction, self.execute,
                                                   auto_start=False)
        self.server.start()

    def execute(self, goal) -> None:
        """Serve one goal until it succeeds, aborts or is preempted."""
        target = goal.target_pose
        frame = target.header.frame_id or self.frame_id
        if frame.lstrip("/") != self.frame_id:
            self.server.set_aborted(MoveBaseResult(), f"{self.robot_id}: goal frame {frame!r} is not "
                                                      f"{self.frame_id!r} (no tf lookups here)")
            return
        target.header.frame_id = self.frame_id
        target.header.stamp = rospy.Time.now()
        self.tracker.start(target.pose.position.x, target.pose.position.y, target.header.stamp)
        self.goal_pub.publish(target)
        rospy.loginfo("move_base_server: %s goal (%.2f, %.2f) sent", self.robot_id,
                      target.pose.position.x, target.pose.position.y)
        while not rospy.is_shutdown():
            if self.server.is_preempt_requested():
                self._preempt()
                return
            verdict, text = self.tracker.outcome()
            if verdict == SUCCEEDED:
                self.server.set_succeeded(MoveBaseResult(), text)
                return
            if verdict == ABORTED:
                rospy.logwarn("move_base_server: %s", text)
                self.server.set_aborted(MoveBaseResult(), text)
                return
            self._feedback()
            rospy.sleep(self.period)
        self.server.set_aborted(MoveBaseResult(), f"{self.robot_id}: shutting down")

    def _preempt(self) -> None:
        state = self.tracker.state
        if not self.server.is_new_goal_available() and state is not None:
            hold = self._pose(state)
            self.tracker.start(hold.pose.position.x, hold.pose.position.y, hold.header.stamp)
            self.goal_pub.publish(hold)  # cancelled: stay where it is
        self.server.set_preempted(MoveBaseResult(), f"{self.robot_id}: goal preempted")

    def _pose(self, state: RobotState) -> PoseStamped:
        pose = PoseStamped()
        pose.header.frame_id, pose.header.stamp = self.frame_id, rospy.Time.now()
        pose.pose.position.x, pose.pose.position.y = state.pose.x, state.pose.y
        pose.pose.orientation = yaw_to_quaternion(state.pose.theta)
        return pose

    def _feedback(self) -> None:
        state = self.tracker.state
        if state is None:
            return
        self.server.publish_feedback(MoveBaseFeedback(base_position=self._pose(state)))
        self.remaining_pub.publish(Float64(data=state.weight))


def main() -> None:
    """Run the node."""
    rospy.init_node("move_base_server")
    logbridge.attach()
    MoveBaseServer()
    rospy.spin()
