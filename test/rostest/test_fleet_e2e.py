#!/usr/bin/env python3
"""rostest: the full stack drives a fleet home safely, and a dead local planner stops only its robot."""
import math
import threading
import time
import unittest

import rosnode
import rospy
import rostest
from geometry_msgs.msg import PoseStamped

from ommp_ros1.can import codec
from ommp_ros1.can.bus import open_bus
from ommp_ros1.msg import RobotState
from ommp_ros1.ros.fleet_spawner import can_channel
from ommp_ros1.scenario import load_named

START_TIMEOUT_S = 1200.0  # first run: the local NLP compiles before the robots start
MOTION_ID = 0x111
RATE_TOLERANCE_HZ = 10.0  # 5 %: a loaded 2-core CI machine; `bench can` measures the real jitter
GOAL_TOLERANCE_M = 0.3


class Fleet:
    """True poses, states and the smallest true separation seen, for every robot."""

    def __init__(self, ids):
        self.lock = threading.Lock()
        self.pose, self.state, self.moving_since = {}, {}, {}
        self.min_separation, self.closest = math.inf, None
        self.subs = [rospy.Subscriber(f"{rid}/true_pose", PoseStamped, self._on_pose, rid, queue_size=20)
                     for rid in ids]
        self.subs += [rospy.Subscriber(f"{rid}/state", RobotState, self._on_state, rid, queue_size=20)
                      for rid in ids]

    def _on_pose(self, msg, rid):
        xy = (msg.pose.position.x, msg.pose.position.y)
        with self.lock:
            self.pose[rid] = xy
            for other, oxy in self.pose.items():
                if other != rid:
                    d = math.dist(xy, oxy)
                    if d < self.min_separation:
                        self.min_separation, self.closest = d, (rid, other, rospy.get_time())

    def _on_state(self, msg, rid):
        with self.lock:
            self.state[rid] = msg
            if msg.status == RobotState.MOVING and rid not in self.moving_since:
                self.moving_since[rid] = rospy.get_time()

    def status(self, rid):
        with self.lock:
            return self.state[rid].status if rid in self.state else None


def sniff(port, channel, seconds):
    """(0x111 frames per second, their linear speeds) on one robot's loopback channel."""
    bus = open_bus({"interface": "socketcand", "host": "127.0.0.1", "port": port, "channel": channel})
    try:
        end, first, count, speeds = time.monotonic() + seconds, None, 0, []
        while time.monotonic() < end:
            frame = bus.recv(timeout=0.1)
            if frame is None or frame.arbitration_id != MOTION_ID:
                continue
            first = frame.timestamp if first is None else first
            last, count = frame.timestamp, count + 1
            speeds.append(codec.decode(frame.arbitration_id, bytes(frame.data)).linear)
        return ((count - 1) / (last - first) if count > 1 else 0.0), speeds
    finally:
        bus.shutdown()


class FleetTest(unittest.TestCase):
    """One run of the whole sequence; every check is reported (not only the first that fails)."""

    def test_fleet(self):
        scenario = load_named(rospy.get_param("~scenario"), int(rospy.get_param("~robots")))
        ids = [r.id for r in scenario.robots]
        port, bound = int(rospy.get_param("~can_port")), float(rospy.get_param("~arrival_bound_s"))
        ns = rospy.get_namespace()
        victim, others = ids[-1], ids[:-1]
        fleet, problems, lines = Fleet(ids), [], []

        def check(ok, message):
            lines.append(("ok   " if ok else "FAIL ") + message)
            (rospy.loginfo if ok else rospy.logerr)("fleet_e2e: %s", lines[-1])
            if not ok:
                problems.append(message)

        deadline = time.monotonic() + START_TIMEOUT_S
        while len(fleet.moving_since) < len(ids) and time.monotonic() < deadline:
            time.sleep(0.2)
        self.assertEqual(sorted(fleet.moving_since), sorted(ids), "robots that never moved: "
                         f"{sorted(set(ids) - set(fleet.moving_since))}")

        rate, speeds = sniff(port, can_channel(ns, ids[0]), 2.0)  # 0x111 while driving
        check(abs(rate - 200.0) <= RATE_TOLERANCE_HZ, f"0x111 on {ids[0]} while driving: {rate:.1f} Hz")
        check(any(abs(v) > 0.05 for v in speeds), f"{ids[0]}: motion commanded on the bus")

        self.assertNotEqual(fleet.status(victim), RobotState.ARRIVED, f"{victim} arrived too early")
        killed, _ = rosnode.kill_nodes([rospy.resolve_name(f"{victim}/local_planner")])
        self.assertTrue(killed, f"could not kill {victim}/local_planner")
        time.sleep(3.0)  # command timeout 0.1 s, then the base brakes at its limits
        rate, speeds = sniff(port, can_channel(ns, victim), 2.0)
        check(abs(rate - 200.0) <= RATE_TOLERANCE_HZ, f"0x111 on {victim} after its planner died: "
                                                     f"{rate:.1f} Hz")
        check(bool(speeds) and all(v == 0.0 for v in speeds),
              f"{victim}: only zero-speed commands after the kill (seen {sorted(set(speeds))[:5]})")
        with fleet.lock:
            parked = fleet.pose[victim]
        time.sleep(2.0)
        with fleet.lock:
            drift = math.dist(parked, fleet.pose[victim])
        check(drift < 0.01, f"{victim} stopped: moved {drift:.4f} m in 2 s")

        arrive_by = time.monotonic() + bound
        while True:  # one snapshot: a robot at its goal may report STOPPED a moment later (stale odometry)
            status = {r: fleet.status(r) for r in others}
            if time.monotonic() >= arrive_by or all(s == RobotState.ARRIVED for s in status.values()):
                break
            time.sleep(0.5)
        # The dead robot may stand where another's goal is: arriving there would be a collision,
        # so that robot must stop as near its goal as the planners' safety distance d0 allows.
        margin = float(rospy.get_param(f"{ids[0]}/local_planner/local_planner/barrier/margin_m", 0.05))
        d0 = 2.0 * scenario.robot_radius + margin
        for rid in others:
            spec = next(r for r in scenario.robots if r.id == rid)
            with fleet.lock:
                off = math.dist(fleet.pose[rid], spec.goal[:2])
            blocked = d0 - math.dist(spec.goal[:2], parked)
            if blocked <= 0.0:
                check(status[rid] == RobotState.ARRIVED and off < GOAL_TOLERANCE_M,
                      f"{rid} arrived within {bound:.0f} s of the kill (status {status[rid]}, "
                      f"true pose {off:.3f} m from its goal)")
            else:
                check(off < blocked + GOAL_TOLERANCE_M,
                      f"{rid} stopped as near its goal as the dead {victim} allows within {bound:.0f} s "
                      f"({off:.3f} m from its goal, which lies {d0 - blocked:.3f} m from {victim}; d0 {d0:.2f} m)")
        limit = 2.0 * scenario.robot_radius
        check(fleet.min_separation >= limit, f"true poses never closer than {limit:.2f} m: smallest "
                                             f"{fleet.min_separation:.3f} m {fleet.closest}")
        self.assertFalse(problems, "\n" + "\n".join(lines))


if __name__ == "__main__":
    rospy.init_node("test_fleet_e2e")
    rostest.rosrun("ommp_ros1", "test_fleet_e2e", FleetTest)
