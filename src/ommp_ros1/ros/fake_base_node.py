"""``fake_base``: a simulated AgileX base on a CAN bus, with fault injection and ground truth.

Parameters (private):
    ~bus (dict): python-can keywords (as for ``base_driver``; the same channel).
    ~bus_timeout (float, 10): how long to wait for the bus to appear [s].
    ~fake_base (dict): :class:`ommp_ros1.can.config.FakeBaseConfig` (``config/fake_base.yaml``).
    ~initial_pose ([x, y, yaw], optional): start pose in ~frame_id (overrides x_m, y_m, yaw_rad).
    ~frame_id (str, "map") and ~pose_rate (float, 50 Hz): of ``true_pose``.
Publishes: ``true_pose`` (geometry_msgs/PoseStamped), the simulated ground truth.
Subscribes (fault injection at run time, private topics):
    ``~estop`` (std_msgs/Bool), ``~reboot`` (std_msgs/Empty), ``~error_code`` (std_msgs/UInt16),
    ``~loss_probability`` (std_msgs/Float64), ``~latency`` (std_msgs/Float64, seconds).
"""
from __future__ import annotations

import argparse
import sys

import rospy
from geometry_msgs.msg import PoseStamped
from std_msgs.msg import Bool, Empty, Float64, UInt16

from ..can.bus import describe, open_bus
from ..can.config import FakeBaseConfig
from ..can.fake_base import FakeBase
from ..config import from_dict
from ..errors import OmmpError
from . import logbridge
from .base_driver_node import read_bus_params
from .conversions import pose_to_msg


def _config() -> FakeBaseConfig:
    data = dict(rospy.get_param("~fake_base", {}) or {})
    initial = rospy.get_param("~initial_pose", None)
    if initial is not None:
        data["x_m"], data["y_m"], data["yaw_rad"] = (float(v) for v in initial)
    return from_dict(FakeBaseConfig, data, "~fake_base")


def main() -> None:
    """Run the node."""
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args(rospy.myargv(sys.argv)[1:])
    rospy.init_node("fake_base")
    logbridge.attach()
    try:
        config = _config()
        params = read_bus_params()
        bus = open_bus(params, timeout_s=float(rospy.get_param("~bus_timeout", 10.0)))
    except (OmmpError, TypeError, ValueError) as err:
        logbridge.fatal("fake_base: %s", err)
    base = FakeBase(bus, config).start()

    def shutdown() -> None:
        base.close()
        bus.shutdown()

    rospy.on_shutdown(shutdown)
    frame_id = rospy.get_param("~frame_id", "map")
    pose_pub = rospy.Publisher("true_pose", PoseStamped, queue_size=10)

    def publish(_event) -> None:
        msg = PoseStamped(pose=pose_to_msg(base.true_pose()))
        msg.header.stamp, msg.header.frame_id = rospy.Time.now(), frame_id
        pose_pub.publish(msg)

    def guarded(action):
        def callback(msg) -> None:
            try:
                action(msg)
            except ValueError as err:
                rospy.logwarn(f"fake_base: {err}")
        return callback

    rospy.Subscriber("~estop", Bool, guarded(lambda m: base.estop(m.data)))
    rospy.Subscriber("~reboot", Empty, guarded(lambda m: base.reboot()))
    rospy.Subscriber("~error_code", UInt16, guarded(lambda m: base.set_error(m.data)))
    rospy.Subscriber("~loss_probability", Float64, guarded(lambda m: base.set_loss(m.data)))
    rospy.Subscriber("~latency", Float64, guarded(lambda m: base.set_latency(m.data)))
    rospy.Timer(rospy.Duration(1.0 / float(rospy.get_param("~pose_rate", 50.0))), publish)
    rospy.loginfo("fake_base: %s model on %s, in standby", config.model, describe(params))
    rospy.spin()
