#!/usr/bin/env python3
"""rostest: the global_planner node's topics, per-robot failures and run-time goals."""
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from geometry_msgs.msg import Point, PoseStamped
from ommp_ros1.msg import (MovingObstacleArray, NeighbourSet, PlannerStatus, ReplanRequest, RobotState,
                           WeightedPath)
from rosgraph_msgs.msg import Log

from ommp_ros1.scenario import load_named


class GlobalPlannerNodeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.scenario = load_named(rospy.get_param("~scenario"))
        cls.ids = [r.id for r in cls.scenario.robots]
        cls.lock = threading.Lock()
        cls.paths = {i: [] for i in cls.ids}
        cls.status = {i: [] for i in cls.ids}
        cls.near = {i: [] for i in cls.ids}
        for rid in cls.ids:
            rospy.Subscriber(f"{rid}/weighted_path", WeightedPath, cls._keep, (cls.paths, rid))
            rospy.Subscriber(f"{rid}/planner_status", PlannerStatus, cls._keep, (cls.status, rid))
            rospy.Subscriber(f"{rid}/neighbours", NeighbourSet, cls._keep, (cls.near, rid))
        cls.goal_pub = {rid: rospy.Publisher(f"{rid}/goal", PoseStamped, queue_size=2) for rid in cls.ids}
        cls.state_pub = {rid: rospy.Publisher(f"{rid}/state", RobotState, queue_size=2) for rid in cls.ids}
        cls.replan_pub = rospy.Publisher(f"{cls.ids[3]}/replan_request", ReplanRequest, queue_size=2)
        cls.logs, cls.unresponsive = [], []
        rospy.Subscriber("/rosout", Log, cls._keep_log, queue_size=50)
        rospy.Subscriber("unresponsive_robots", MovingObstacleArray, cls._keep_unresponsive, queue_size=5)

    @classmethod
    def _keep_log(cls, msg):
        with cls.lock:
            cls.logs.append((time.monotonic(), msg.msg))

    @classmethod
    def _keep_unresponsive(cls, msg):
        with cls.lock:
            cls.unresponsive.append((time.monotonic(), msg))

    @classmethod
    def _keep(cls, msg, where):
        store, rid = where
        with cls.lock:
            store[rid].append((time.monotonic(), msg))

    def _wait(self, predicate, timeout=30.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with self.lock:
                if predicate():
                    return True
            time.sleep(0.05)
        return False

    def _goal(self, rid, x, y):
        msg = PoseStamped()
        msg.header.frame_id = "map"
        msg.pose.position.x, msg.pose.position.y = x, y
        msg.pose.orientation.w = 1.0
        for _ in range(20):  # until the node's subscriber is connected
            if self.goal_pub[rid].get_num_connections():
                break
            time.sleep(0.1)
        self.goal_pub[rid].publish(msg)

    def test_1_every_robot_gets_a_path_from_start_to_goal(self):
        self.assertTrue(self._wait(lambda: all(self.paths[i] for i in self.ids)))
        for robot in self.scenario.robots:
            msg = self.paths[robot.id][-1][1]
            xy = np.array([[p.pose.position.x, p.pose.position.y] for p in msg.path.poses])
            self.assertTrue(np.allclose(xy[0], robot.start[:2], atol=1e-6))
            self.assertTrue(np.allclose(xy[-1], robot.goal[:2], atol=1e-6))
            self.assertLessEqual(np.linalg.norm(np.diff(xy, axis=0), axis=1).max(), 0.05 + 1e-9)
            self.assertEqual(len(msg.weight), len(xy))
            self.assertAlmostEqual(msg.weight[-1], 0.0)
            self.assertGreaterEqual(msg.revision, 1)

    def test_2_neighbour_sets_at_10_hz(self):
        a, b = self.ids[0], self.ids[1]
        stop = threading.Event()

        def feed():
            while not stop.is_set():
                for rid, (x, y) in ((a, (2.0, 7.0)), (b, (2.0, 8.0))):
                    msg = RobotState(robot_id=rid)
                    msg.header.stamp = rospy.Time.now()
                    msg.pose.x, msg.pose.y = x, y
                    self.state_pub[rid].publish(msg)
                time.sleep(0.05)
        feeder = threading.Thread(target=feed, daemon=True)
        feeder.start()
        try:
            self.assertTrue(self._wait(lambda: any(b in m.neighbours for _, m in self.near[a])))
            t0 = time.monotonic()
            time.sleep(2.0)
            with self.lock:
                count = sum(1 for t, _ in self.near[a] if t >= t0)
                last = self.near[a][-1][1]
        finally:
            stop.set()
        self.assertGreaterEqual(count, 16)  # 10 Hz over 2 s, slack for a loaded machine
        self.assertEqual(list(last.neighbours), [b])
        self.assertAlmostEqual(last.distance[0], 1.0, places=6)

    def test_3_bad_goal_keeps_the_old_path_and_the_others_are_served(self):
        rid, other = self.ids[0], self.ids[1]
        self.assertTrue(self._wait(lambda: self.paths[rid] and self.paths[other]))
        revision = self.paths[rid][-1][1].revision
        grid = self.scenario.map
        rows, cols = np.nonzero(grid.blocked[5:-5, 5:-5])
        x, y = grid.cell_to_world(rows[len(rows) // 2] + 5, cols[len(cols) // 2] + 5)
        t0 = time.monotonic()
        self._goal(rid, float(x), float(y))
        self.assertTrue(self._wait(lambda: any(t > t0 and m.code == PlannerStatus.GOAL_OCCUPIED
                                               for t, m in self.status[rid])))
        message = [m for t, m in self.status[rid] if t > t0][-1].message
        self.assertIn(f"robot {rid}", message)
        self.assertIn("cell (", message)
        # re-broadcasts go on: the robot keeps its old revision, the others are served
        self.assertTrue(self._wait(lambda: any(t > t0 + 1.0 for t, _ in self.paths[rid])
                                   and any(t > t0 + 1.0 for t, _ in self.paths[other])))
        self.assertEqual(self.paths[rid][-1][1].revision, revision)
        # a good goal is planned at run time from the robot's latest state
        goal = self.scenario.robots[1].goal
        t1 = time.monotonic()
        self._goal(rid, goal.x, goal.y - 0.0)
        self.assertTrue(self._wait(lambda: any(t > t1 and m.revision > revision
                                               for t, m in self.paths[rid])))
        last = self.paths[rid][-1][1].path.poses[-1].pose.position
        self.assertAlmostEqual(last.x, goal.x, places=6)
        self.assertAlmostEqual(last.y, goal.y, places=6)

    def test_4_replan_request_is_answered(self):
        rid = self.ids[3]
        robot = self.scenario.robots[3]
        self.assertTrue(self._wait(lambda: self.paths[rid]))
        revision = self.paths[rid][-1][1].revision
        msg = ReplanRequest(robot_id=rid, blocking_robots=[self.ids[0]], avoid_radius=0.7)
        msg.header.frame_id = "map"
        msg.pose.x, msg.pose.y = robot.start.x, robot.start.y
        path = self.paths[rid][-1][1].path.poses
        msg.avoid = [Point(x=p.pose.position.x, y=p.pose.position.y) for p in path[len(path) // 2::10][:5]]
        t0 = time.monotonic()
        for _ in range(20):
            if self.replan_pub.get_num_connections():
                break
            time.sleep(0.1)
        self.replan_pub.publish(msg)
        answered = self._wait(lambda: any(t > t0 and (m.code == PlannerStatus.REPLAN_REJECTED or
                                                      "revision" in m.message)
                                          for t, m in self.status[rid]))
        self.assertTrue(answered)
        status = [m for t, m in self.status[rid] if t > t0][-1]
        if status.code == PlannerStatus.OK:
            self.assertTrue(self._wait(lambda: self.paths[rid][-1][1].revision > revision
                                       and self.paths[rid][-1][1].replanned))


    def _xy(self, rid):
        return np.array([[p.pose.position.x, p.pose.position.y] for p in self.paths[rid][-1][1].path.poses])

    def _states_then_silence(self, rid, x, y, seconds=1.0):
        """Publish ``rid``'s state at (x, y) for ``seconds``, then nothing (its planner died)."""
        for _ in range(20):
            if self.state_pub[rid].get_num_connections():
                break
            time.sleep(0.1)
        for _ in range(int(seconds / 0.05)):
            msg = RobotState(robot_id=rid, status=RobotState.MOVING)
            msg.header.stamp, msg.header.frame_id = rospy.Time.now(), "map"
            msg.pose.x, msg.pose.y = x, y
            self.state_pub[rid].publish(msg)
            time.sleep(0.05)

    def test_5_a_path_through_an_unresponsive_robot_is_replanned_without_a_request(self):
        rid, dead = self.ids[3], self.ids[2]
        self.assertTrue(self._wait(lambda: self.paths[rid]))
        xy = self._xy(rid)
        revision = self.paths[rid][-1][1].revision
        # the dead robot stops on rid's path, in the corridor (x = 10 m)
        spot = xy[int(np.argmin(np.abs(xy[:, 0] - 10.0)))]
        t0 = time.monotonic()
        self._states_then_silence(dead, float(spot[0]), float(spot[1]))
        self.assertTrue(self._wait(lambda: any(
            t > t0 and dead in [o.id for o in m.obstacles] for t, m in self.unresponsive), 10.0))
        seen = next(o for t, m in self.unresponsive if t > t0 for o in m.obstacles if o.id == dead)
        # its radius with the margin of a robot that cannot react (~unresponsive_margin, 0.1 m)
        self.assertAlmostEqual(seen.radius, self.scenario.robot_radius + 0.1, places=6)
        self.assertAlmostEqual(seen.points[0].x, float(spot[0]), places=3)
        self.assertTrue(self._wait(lambda: self.paths[rid][-1][1].revision > revision, 30.0),
                        f"{rid} was not replanned round the unresponsive {dead}")
        self.assertTrue(self.paths[rid][-1][1].replanned)
        gap = np.hypot(*(self._xy(rid) - spot).T).min()
        self.assertGreaterEqual(gap, 0.7, f"the new path passes {gap:.3f} m from {dead}")
        # the status follows the path message
        self.assertTrue(self._wait(lambda: any(t > t0 and f"runs through {dead} (unresponsive)" in m.message
                                               for t, m in self.status[rid]), 10.0),
                        [m.message for t, m in self.status[rid] if t > t0])

    def test_6_bad_replan_requests_and_an_unresponsive_robot_off_the_map_are_logged(self):
        rid = self.ids[3]
        self.assertTrue(self._wait(lambda: self.paths[rid] and self.status[rid]))
        time.sleep(1.0)  # let earlier tests' last statuses arrive
        revisions = {i: self.paths[i][-1][1].revision for i in self.ids}
        t0 = time.monotonic()
        for named in ("zz", self.ids[0]):
            msg = ReplanRequest(robot_id=named, avoid_radius=0.7)
            msg.header.frame_id = "map"
            msg.pose.x, msg.pose.y = 5.8, 6.0
            self.replan_pub.publish(msg)
        self._states_then_silence(self.ids[1], 50.0, -3.0, 0.5)  # its odometry: far off the map
        self.assertTrue(self._wait(lambda: any(
            t > t0 and "names robot 'zz' (not a robot of this fleet" in m for t, m in self.logs), 10.0))
        self.assertTrue(self._wait(lambda: any(
            t > t0 and f"names robot '{self.ids[0]}' (a robot of this fleet), not {rid}" in m
            for t, m in self.logs), 10.0))
        self.assertTrue(self._wait(lambda: any(
            t > t0 and f"robot {self.ids[1]}: blocked at (50.00, -3.00) m" in m and "outside the map" in m
            for t, m in self.logs), 10.0))
        time.sleep(1.5)  # re-broadcasts go on; nothing else changed
        with self.lock:
            self.assertFalse([m for t, m in self.status[rid] if t > t0])
            self.assertEqual({i: self.paths[i][-1][1].revision for i in self.ids}, revisions)
            self.assertTrue(all(any(t > t0 + 1.0 for t, _ in self.paths[i]) for i in self.ids))


if __name__ == "__main__":
    rospy.init_node("test_global_planner")
    only = rospy.get_param("~only", "")
    if only:  # a launch that checks one behaviour runs just that test
        for name in [n for n in dir(GlobalPlannerNodeTest) if n.startswith("test_") and n != only]:
            delattr(GlobalPlannerNodeTest, name)
    rostest.rosrun("ommp_ros1", "test_global_planner", GlobalPlannerNodeTest)
