#!/usr/bin/env python3
"""rostest: base_driver + fake_base + can_bus across processes (suite chosen by ~suite).

motion: a wheel command moves the fake base at the commanded speed, odometry and tf
follow; command loss stops it (the driver's command watchdog).
faults: a fake reboot trips the feedback watchdog and is re-enabled; an e-stop shows in
/diagnostics; garbage frames on the bus are ignored and counted.
"""
import math
import sys
import time
import unittest

import can
import rospy
import rostest
import tf2_ros
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from std_msgs.msg import Bool, Empty

from ommp_ros1.can.bus import open_bus
from ommp_ros1.msg import WheelCommand

TRACK = 0.45  # scout_mini


class Fixture:
    """Latest diagnostics, true pose and odometry, plus a wheel-command publisher."""

    def __init__(self):
        self.diag, self.pose, self.odom = {}, None, None
        self.hardware = {}  # every status name seen on /diagnostics -> its hardware_id
        self.name = rospy.get_namespace() + "base_driver"  # the driver node's name
        rospy.Subscriber("/diagnostics", DiagnosticArray, self._on_diag)
        rospy.Subscriber("true_pose", PoseStamped, lambda m: setattr(self, "pose", m))
        rospy.Subscriber("odom", Odometry, lambda m: setattr(self, "odom", m))
        self.cmd = rospy.Publisher("wheel_cmd", WheelCommand, queue_size=10)

    def _on_diag(self, msg):
        for status in msg.status:
            self.hardware[status.name] = status.hardware_id
            if status.name == self.name:
                self.diag = dict((kv.key, kv.value) for kv in status.values)
                self.diag["_level"], self.diag["_message"] = status.level, status.message

    def wait(self, predicate, timeout, what):
        end = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > end or rospy.is_shutdown():
                raise AssertionError(f"timed out after {timeout} s waiting for {what}; diagnostics {self.diag}")
            time.sleep(0.02)

    def drive(self, v_right, v_left, seconds, rate=100.0):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.cmd.publish(WheelCommand(v_right=v_right, v_left=v_left))
            time.sleep(1.0 / rate)

    def running(self):
        return self.diag.get("state") == "running" and self.diag.get("control_mode") == "can"

    def position(self):
        return self.pose.pose.position.x, self.pose.pose.position.y


class MotionTest(unittest.TestCase):
    def test_1_wheel_command_moves_the_base_and_odometry_follows(self):
        f = FIXTURE
        f.wait(f.running, 20.0, "driver running in CAN mode")
        f.wait(lambda: f.pose is not None, 5.0, "true_pose")
        other = rospy.wait_for_message("/r1/true_pose", PoseStamped, timeout=10.0).pose.position
        start = f.position()
        f.drive(0.45, 0.35, 1.5)  # 0.4 m/s, 0.222 rad/s
        (x0, y0), t0 = f.position(), time.monotonic()
        f.drive(0.45, 0.35, 1.0)
        (x1, y1), t1 = f.position(), time.monotonic()
        speed = math.hypot(x1 - x0, y1 - y0) / (t1 - t0)
        self.assertAlmostEqual(speed, 0.4, delta=0.04)
        self.assertAlmostEqual(f.odom.twist.twist.linear.x, 0.4, delta=0.002)
        self.assertAlmostEqual(f.odom.twist.twist.angular.z, 0.1 / TRACK, delta=0.002)
        self.assertEqual((f.odom.header.frame_id, f.odom.child_frame_id), ("r0/odom", "r0/base_link"))
        # odometry starts at zero; map -> r0/odom is the initial pose, so map -> base_link ~ truth
        self.assertGreater(math.hypot(x1 - start[0], y1 - start[1]), 0.5)
        still = rospy.wait_for_message("/r1/true_pose", PoseStamped, timeout=5.0).pose.position
        self.assertEqual((still.x, still.y), (other.x, other.y))  # r1's bus carried none of it
        self.assertEqual((still.x, still.y), (5.0, 2.0))
        buffer = tf2_ros.Buffer()
        tf2_ros.TransformListener(buffer)
        transform = buffer.lookup_transform("map", "r0/base_link", rospy.Time(0), rospy.Duration(5.0))
        x, y = f.position()
        self.assertLess(math.hypot(transform.transform.translation.x - x, transform.transform.translation.y - y),
                        0.08)

    def test_2_command_loss_stops_the_base(self):
        f = FIXTURE
        f.drive(0.3, 0.3, 0.5)
        time.sleep(0.6)  # cmd_timeout 0.1 s, then braking from 0.3 m/s at 1.5 m/s^2
        (x0, y0), t0 = f.position(), time.monotonic()
        time.sleep(0.5)
        (x1, y1) = f.position()
        self.assertLess(math.hypot(x1 - x0, y1 - y0) / (time.monotonic() - t0), 0.01)
        f.wait(lambda: f.diag.get("cmd_timed_out") == "True", 2.0, "cmd_timed_out in diagnostics")
        self.assertEqual(f.diag["state"], "running")


    def test_3_each_driver_has_its_own_status(self):
        f = FIXTURE
        names = ("/r0/base_driver", "/r1/base_driver")
        f.wait(lambda: all(n in f.hardware for n in names), 5.0, f"statuses {names}")
        self.assertEqual(f.hardware["/r0/base_driver"], "scout_mini on socketcand r0@127.0.0.1:29611")
        self.assertEqual(f.hardware["/r1/base_driver"], "scout_mini on socketcand r1@127.0.0.1:29611")


class FaultTest(unittest.TestCase):
    def test_1_reboot_trips_the_feedback_watchdog_and_is_re_enabled(self):
        f = FIXTURE
        f.wait(f.running, 20.0, "driver running in CAN mode")
        # A fault may already be counted from start-up (the driver up before the base): waiting
        # for ">= 1" then passed at once and the test drove into the reboot's silence.
        before = int(f.diag.get("count_feedback_faults", 0))
        rospy.Publisher("fake_base/reboot", Empty, queue_size=1, latch=True).publish(Empty())
        f.wait(lambda: int(f.diag.get("count_feedback_faults", 0)) > before, 5.0, "a feedback fault")
        f.wait(f.running, 5.0, "re-enabled after the reboot")
        start = f.position()
        f.drive(0.3, 0.3, 1.0)
        self.assertGreater(math.hypot(f.position()[0] - start[0], f.position()[1] - start[1]), 0.1)

    def test_2_estop_shows_in_diagnostics(self):
        f = FIXTURE
        estop = rospy.Publisher("fake_base/estop", Bool, queue_size=1, latch=True)
        estop.publish(Bool(data=True))
        f.wait(lambda: f.diag.get("_message") == "e-stop", 5.0, "e-stop in diagnostics")
        self.assertEqual(f.diag["_level"], 2)  # ERROR
        self.assertEqual(f.diag["vehicle_state"], "1")
        estop.publish(Bool(data=False))
        f.wait(f.running, 5.0, "re-enabled after the e-stop")

    def test_3_garbage_frames_are_ignored_and_counted(self):
        f = FIXTURE
        f.wait(f.running, 5.0, "driver running")
        before = {k: int(f.diag.get(f"count_{k}", 0)) for k in ("unknown", "short")}
        bus = open_bus(rospy.get_param("~bus"))
        try:
            time.sleep(0.2)
            bus.send(can.Message(arbitration_id=0x7FF, data=b"\x00" * 8, is_extended_id=False))
            bus.send(can.Message(arbitration_id=0x221, data=b"\x01\x02", is_extended_id=False))
            bus.send(can.Message(arbitration_id=0x1234567, data=b"\x01", is_extended_id=True))
            # The bus stays open until the driver has counted them: this client never reads the
            # fake base's frames, so closing it sends a TCP reset, which can overtake the three
            # frames at a busy broker (the likely cause of one fresh-clone CI failure: none counted).
            f.wait(lambda: int(f.diag.get("count_short", 0)) == before["short"] + 1, 5.0, "short frame counted")
        finally:
            bus.shutdown()
        self.assertEqual(int(f.diag["count_unknown"]), before["unknown"] + 2)
        self.assertTrue(f.running())


if __name__ == "__main__":
    rospy.init_node("test_base_driver")
    FIXTURE = Fixture()
    suite = rospy.get_param("~suite")
    case = {"motion": MotionTest, "faults": FaultTest}[suite]
    rostest.rosrun("ommp_ros1", f"test_base_driver_{suite}", case, sys.argv)
