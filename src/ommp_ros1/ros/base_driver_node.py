"""``base_driver``: one AgileX base on CAN; wheel commands in, odometry and diagnostics out.

Parameters (private):
    ~bus (dict): python-can keywords, default ``{interface: socketcan, channel: can0,
        bitrate: 500000}``; in simulation ``{interface: socketcand, host: 127.0.0.1,
        port: 29536, channel: <robot id>}`` (the ``can_bus`` node).
    ~bus_timeout (float, 10): how long to wait for the bus to appear [s].
    ~driver (dict): :class:`ommp_ros1.can.config.DriverConfig` (``config/driver.yaml``).
    ~frame_prefix (str, default: the node's namespace, e.g. ``r0``): frames
        ``<prefix>/odom`` and ``<prefix>/base_link``.
    ~initial_pose ([x, y, yaw], optional): publish the static tf ``map -> <prefix>/odom``.
    ~publish_tf (bool, true): broadcast ``<prefix>/odom -> <prefix>/base_link``.
    ~odom_rate (float, 50) and ~diagnostics_rate (float, 1): publication rates [Hz].
Subscribes: ``wheel_cmd`` (ommp_ros1/WheelCommand, 200 Hz from the local planner).
Publishes: ``odom`` (nav_msgs/Odometry), tf, ``/diagnostics`` (diagnostic_msgs/DiagnosticArray):
    one status named after the node (``/<ns><id>/base_driver``, unique on a master, so a
    fleet's drivers are told apart), hardware_id ``<model> on <bus>``.
A bus that never appears or a bad parameter ends the node with a fatal log and exit
status 1. On shutdown the driver sends zero speed, then standby.
"""
from __future__ import annotations

import argparse
import sys

import rospy
import tf2_ros
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import Odometry
from ommp_ros1.msg import WheelCommand

from ..can import codec
from ..can.bus import describe, open_bus
from ..can.config import DriverConfig
from ..can.driver import BaseDriver, DriverStatus
from ..can.realtime import realtime_other_threads
from ..config import from_dict
from ..errors import ConfigError, OmmpError
from ..geometry import Pose2D
from . import logbridge
from .conversions import pose_to_msg, yaw_to_quaternion

DEFAULT_BUS = {"interface": "socketcan", "channel": "can0", "bitrate": 500000}


def frame_prefix() -> str:
    """``~frame_prefix``, defaulting to the node's namespace without slashes ('' at the root)."""
    return str(rospy.get_param("~frame_prefix", rospy.get_namespace().strip("/")))


def prefixed(prefix: str, frame: str) -> str:
    """``r0`` + ``odom`` -> ``r0/odom``; no prefix -> ``odom``."""
    return f"{prefix}/{frame}" if prefix else frame


def read_bus_params() -> dict:
    """``~bus`` as a dict of python-can keywords (a non-dict is a ConfigError)."""
    params = rospy.get_param("~bus", DEFAULT_BUS)
    if not isinstance(params, dict):
        raise ConfigError(f"~bus must be a dictionary of python-can keywords, got {params!r}")
    return dict(params)


def main() -> None:
    """Run the node."""
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args(rospy.myargv(sys.argv)[1:])
    rospy.init_node("base_driver")
    logbridge.attach()
    try:
        config = from_dict(DriverConfig, rospy.get_param("~driver", {}), "~driver")
        params = read_bus_params()
        bus = open_bus(params, timeout_s=float(rospy.get_param("~bus_timeout", 10.0)))
    except OmmpError as err:
        logbridge.fatal("base_driver: %s", err)
    driver = BaseDriver(bus, config).start()

    def shutdown() -> None:
        driver.close()
        bus.shutdown()

    rospy.on_shutdown(shutdown)
    adapter = _Adapter(driver, f"{config.model} on {describe(params)}")
    if config.tx_realtime_priority > 0:
        realtime_other_threads(max(1, config.tx_realtime_priority - 2))
    adapter.spin()


class _Adapter:
    """Wires one :class:`BaseDriver` to topics, tf and diagnostics."""

    def __init__(self, driver: BaseDriver, hardware_id: str) -> None:
        self._driver = driver
        self._hardware_id = hardware_id
        prefix = frame_prefix()
        self._odom_frame, self._base_frame = prefixed(prefix, "odom"), prefixed(prefix, "base_link")
        self._name = rospy.get_name()  # carries the fleet and robot namespaces: /fleet_a/r0/base_driver
        self._odom_pub = rospy.Publisher("odom", Odometry, queue_size=10)
        self._diag_pub = rospy.Publisher("/diagnostics", DiagnosticArray, queue_size=10)
        self._tf = tf2_ros.TransformBroadcaster() if rospy.get_param("~publish_tf", True) else None
        initial = rospy.get_param("~initial_pose", None)
        if initial is not None:
            self._static = tf2_ros.StaticTransformBroadcaster()
            self._static.sendTransform(self._transform("map", self._odom_frame, Pose2D(*initial), rospy.Time.now()))
        rospy.Subscriber("wheel_cmd", WheelCommand, self._on_wheel_cmd, queue_size=1, tcp_nodelay=True)
        rospy.Timer(rospy.Duration(1.0 / float(rospy.get_param("~odom_rate", 50.0))), self._publish_odom)
        rospy.Timer(rospy.Duration(1.0 / float(rospy.get_param("~diagnostics_rate", 1.0))), self._publish_diag)

    def spin(self) -> None:
        rospy.loginfo("base_driver: %s, frames %s -> %s", self._hardware_id, self._odom_frame, self._base_frame)
        rospy.spin()

    def _on_wheel_cmd(self, msg: WheelCommand) -> None:
        try:
            self._driver.set_wheel_command(msg.v_right, msg.v_left)
        except ValueError as err:
            rospy.logwarn_throttle(1.0, f"base_driver: {err}; ignored")

    def _transform(self, parent: str, child: str, pose: Pose2D, stamp: rospy.Time) -> TransformStamped:
        out = TransformStamped()
        out.header.stamp, out.header.frame_id, out.child_frame_id = stamp, parent, child
        out.transform.translation.x, out.transform.translation.y = pose.x, pose.y
        out.transform.rotation = yaw_to_quaternion(pose.yaw)
        return out

    def _publish_odom(self, _event) -> None:
        reading = self._driver.odometry()
        if reading.stamp == 0.0:
            return  # no feedback yet
        stamp = rospy.Time.from_sec(reading.stamp)
        msg = Odometry()
        msg.header.stamp, msg.header.frame_id, msg.child_frame_id = stamp, self._odom_frame, self._base_frame
        msg.pose.pose = pose_to_msg(reading.pose)
        msg.twist.twist.linear.x, msg.twist.twist.angular.z = reading.linear, reading.angular
        for i, var in ((0, 1e-3), (7, 1e-3), (35, 1e-2)):  # x, y, yaw [m^2, rad^2]; drifts with distance
            msg.pose.covariance[i] = var
        for i, var in ((0, 1e-4), (35, 1e-3)):
            msg.twist.covariance[i] = var
        self._odom_pub.publish(msg)
        if self._tf is not None:
            self._tf.sendTransform(self._transform(self._odom_frame, self._base_frame, reading.pose, stamp))

    def _publish_diag(self, _event) -> None:
        array = DiagnosticArray()
        array.header.stamp = rospy.Time.now()
        array.status = [diagnostic_status(self._driver.status(), self._name, self._hardware_id)]
        self._diag_pub.publish(array)


def diagnostic_status(status: DriverStatus, name: str, hardware_id: str) -> DiagnosticStatus:
    """One DiagnosticStatus from a driver snapshot: level, summary, and every figure as a key."""
    level, summary = DiagnosticStatus.OK, "running"
    if status.state == "fault" or status.vehicle_state in (1, 2):
        level = DiagnosticStatus.ERROR
        summary = "e-stop" if status.vehicle_state == 1 else (
            "base exception" if status.vehicle_state == 2 else "no motion feedback")
    elif status.state != "running" or status.error_words:
        level, summary = DiagnosticStatus.WARN, (status.state if status.state != "running" else "base errors")
    elif status.cmd_timed_out:
        summary = "running, no wheel command (zero speed)"
    values = {
        "state": status.state,
        "control_mode": "unknown" if status.control_mode is None else codec.control_mode_name(status.control_mode),
        "vehicle_state": "unknown" if status.vehicle_state is None else str(status.vehicle_state),
        "battery_voltage": "unknown" if status.battery_voltage is None else f"{status.battery_voltage:.1f}",
        "error_code": f"0x{status.error_code:04X}",
        "error_words": ", ".join(status.error_words) or "none",
        "cmd_timed_out": str(status.cmd_timed_out),
        "feedback_age_s": "never" if status.feedback_age_s is None else f"{status.feedback_age_s:.3f}",
    }
    values.update({f"rate_0x{ident:03X}_hz": f"{rate:.1f}" for ident, rate in status.rates_hz.items()})
    values.update({f"count_{key}": str(n) for key, n in sorted(status.counts.items())})
    for motor, fields in sorted(status.motors.items()):
        values.update({f"motor{motor}_{key}": f"{value:g}" for key, value in sorted(fields.items())})
    return DiagnosticStatus(level=level, name=name, message=summary, hardware_id=hardware_id,
                            values=[KeyValue(key=k, value=v) for k, v in values.items()])
