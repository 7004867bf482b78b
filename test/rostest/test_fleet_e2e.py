#!/usr/bin/env python3
"""rostest: the full stack drives a fleet home safely, and a dead local planner stops only its robot."""
import collections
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
from ommp_ros1.msg import LocalTrajectory, MovingObstacleArray, RobotState
from ommp_ros1.ros.fleet_spawner import can_channel
from ommp_ros1.scenario import load_named

START_TIMEOUT_S = 1200.0  # first run: the local NLP compiles before the robots start
MOTION_ID = 0x111
RATE_TOLERANCE_HZ = 10.0  # 5 %: a loaded 2-core CI machine; `bench can` measures the real jitter
GOAL_TOLERANCE_M = 0.3
SEEN_TOLERANCE_M = 0.1  # the global planner places a dead robot by its base's odometry
PLAN_LETTER = {LocalTrajectory.SOLVED: "S", LocalTrajectory.FALLBACK: "F", LocalTrajectory.BRAKING: "B",
               LocalTrajectory.EVADING: "E", LocalTrajectory.OVERDUE: "O"}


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
        # what each robot planned and said, for the trace of the closest encounter
        self.plans = {rid: collections.deque(maxlen=20000) for rid in ids}
        self.says = {rid: collections.deque(maxlen=2000) for rid in ids}
        self.subs += [rospy.Subscriber(f"{rid}/local_trajectory", LocalTrajectory, self._on_plan, rid,
                                       queue_size=20) for rid in ids]
        self.unresponsive = {}  # where the global planner tells the fleet a dead robot stands
        self.subs.append(rospy.Subscriber("unresponsive_robots", MovingObstacleArray, self._on_unresponsive,
                                          queue_size=5))

    def _on_pose(self, msg, rid):
        xy = (msg.pose.position.x, msg.pose.position.y)
        with self.lock:
            self.pose[rid] = xy
            for other, oxy in self.pose.items():
                if other != rid:
                    d = math.dist(xy, oxy)
                    if d < self.min_separation:
                        self.min_separation, self.closest = d, (rid, other, rospy.get_time())

    def _on_unresponsive(self, msg):
        with self.lock:
            self.unresponsive = {o.id: (o.points[0].x, o.points[0].y) for o in msg.obstacles if o.points}

    def _on_plan(self, msg, rid):
        with self.lock:
            self.plans[rid].append((rospy.get_time(), PLAN_LETTER.get(msg.status, "?"), msg.solve_time,
                                    msg.cycle_time))

    def _on_state(self, msg, rid):
        with self.lock:
            said = self.says[rid]
            if not said or said[-1][1:] != (msg.status, msg.message):
                said.append((rospy.get_time(), msg.status, msg.message))
            self.state[rid] = msg
            if msg.status == RobotState.MOVING and rid not in self.moving_since:
                self.moving_since[rid] = rospy.get_time()

    def encounter(self, before_s=3.0, after_s=0.5, bucket_s=0.5):
        """Lines tracing the two robots of the closest encounter around it: per ``bucket_s``, the
        plans they published (S solved, F tail, B braking, E evading, O overdue) with the longest
        solve and cycle, then what their states said."""
        if self.closest is None:
            return []
        a, b, t = self.closest
        lines = [f"closest encounter: {a}-{b} {self.min_separation:.3f} m at t0 (plans: S solved, F tail, "
                 "B braking, E evading, O overdue; solve / cycle max ms)"]
        with self.lock:
            for rid in (a, b):
                near = [p for p in self.plans[rid] if t - before_s <= p[0] <= t + after_s]
                for k in range(int((before_s + after_s) / bucket_s)):
                    lo = t - before_s + k * bucket_s
                    part = [p for p in near if lo <= p[0] < lo + bucket_s]
                    if part:
                        lines.append(f"  {rid} t0{lo - t:+.1f}s {''.join(p[1] for p in part):<12} "
                                     f"{max(p[2] for p in part) * 1e3:4.0f} / {max(p[3] for p in part) * 1e3:4.0f}")
                lines += [f"  {rid} t0{w - t:+.1f}s state {st}: {text}" for w, st, text in self.says[rid]
                          if t - before_s <= w <= t + after_s]
        return lines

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
        with fleet.lock:
            seen = fleet.unresponsive.get(victim)
        check(seen is not None and math.dist(seen, parked) < SEEN_TOLERANCE_M,
              f"the fleet sees the dead {victim} where it stands (unresponsive_robots: {seen}, "
              f"{math.dist(seen, parked) if seen else math.inf:.3f} m from its true pose)")
        # The dead robot may stand where another's goal is: arriving there would be a collision,
        # so that robot must stop as near its goal as the planners' safety distance d0 from a
        # dead robot allows.
        margin = float(rospy.get_param(f"{ids[0]}/local_planner/local_planner/barrier/margin_m", 0.05))
        margin += float(rospy.get_param("global_planner/unresponsive_margin", 0.1))  # a dead robot's extra room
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
        if fleet.min_separation < limit:
            lines += fleet.encounter()
        if problems:  # also in the node's log: rostest drops a failed first attempt's results when it retries
            rospy.logerr("fleet_e2e report:\n%s", "\n".join(lines))
        self.assertFalse(problems, "\n" + "\n".join(lines))


if __name__ == "__main__":
    rospy.init_node("test_fleet_e2e")
    rostest.rosrun("ommp_ros1", "test_fleet_e2e", FleetTest)
