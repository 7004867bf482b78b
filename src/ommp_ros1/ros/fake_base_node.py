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
A whole simulated fleet's bases run in one ``fake_fleet`` process instead (same topics).
"""
from __future__ import annotations

import argparse
import sys
from typing import Any, Mapping, Optional, Sequence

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


def base_config(data: Mapping[str, Any], initial: Optional[Sequence[float]], where: str) -> FakeBaseConfig:
    """The base's configuration from a ``fake_base`` dict, with ``initial`` [x, y, yaw] as its pose."""
    data = dict(data or {})
    if initial is not None:
        data["x_m"], data["y_m"], data["yaw_rad"] = (float(v) for v in initial)
    return from_dict(FakeBaseConfig, data, where)


class BaseTopics:
    """One base's ROS side: ``<prefix>true_pose`` and the fault-injection topics under ``<private>``."""

    def __init__(self, base: FakeBase, prefix: str, private: str, frame_id: str) -> None:
        self.base, self.frame_id = base, frame_id
        self.pub = rospy.Publisher(f"{prefix}true_pose", PoseStamped, queue_size=10)
        self.subs = [rospy.Subscriber(f"{private}{topic}", kind, self._guarded(action))
                     for topic, kind, action in (
                         ("estop", Bool, lambda m: base.estop(m.data)),
                         ("reboot", Empty, lambda m: base.reboot()),
                         ("error_code", UInt16, lambda m: base.set_error(m.data)),
                         ("loss_probability", Float64, lambda m: base.set_loss(m.data)),
                         ("latency", Float64, lambda m: base.set_latency(m.data)))]

    def publish(self, stamp: rospy.Time) -> None:
        """The base's true pose now."""
        msg = PoseStamped(pose=pose_to_msg(self.base.true_pose()))
        msg.header.stamp, msg.header.frame_id = stamp, self.frame_id
        self.pub.publish(msg)

    @staticmethod
    def _guarded(action):
        def callback(msg) -> None:
            try:
                action(msg)
            except ValueError as err:
                rospy.logwarn(f"fake_base: {err}")
        return callback


def main() -> None:
    """Run the node."""
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args(rospy.myargv(sys.argv)[1:])
    rospy.init_node("fake_base")
    logbridge.attach()
    try:
        config = base_config(rospy.get_param("~fake_base", {}), rospy.get_param("~initial_pose", None),
                             "~fake_base")
        params = read_bus_params()
        bus = open_bus(params, timeout_s=float(rospy.get_param("~bus_timeout", 10.0)))
    except (OmmpError, TypeError, ValueError) as err:
        logbridge.fatal("fake_base: %s", err)
    base = FakeBase(bus, config).start()

    def shutdown() -> None:
        base.close()
        bus.shutdown()

    rospy.on_shutdown(shutdown)
    topics = BaseTopics(base, "", "~", rospy.get_param("~frame_id", "map"))
    rospy.Timer(rospy.Duration(1.0 / float(rospy.get_param("~pose_rate", 50.0))),
                lambda _event: topics.publish(rospy.Time.now()))
    rospy.loginfo("fake_base: %s model on %s, in standby", config.model, describe(params))
    rospy.spin()
