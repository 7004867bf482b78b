"""``fake_fleet``: a simulated fleet's AgileX bases in one process, one per robot channel.

The bases of a fleet on one machine cost less CPU in one process than as a
``fake_base`` node each (one rospy node instead of N; 8 bases: ~0.2 instead of
~0.4 of a core on the development machine), which leaves the cores to the local
planners. Each base behaves and is named exactly as a robot's ``fake_base`` node.

Parameters (private):
    ~robots (list of {id, channel, x, y, yaw}): the robots, their bus channels and
        start poses in ~frame_id [m, rad].
    ~bus (dict): python-can keywords shared by all robots (``channel`` is each robot's).
    ~bus_timeout (float, 10): how long to wait for a robot's bus to appear [s].
    ~fake_base (dict): :class:`ommp_ros1.can.config.FakeBaseConfig`, for every base.
    ~frame_id (str, "map") and ~pose_rate (float, 50 Hz): of the true poses.
Publishes: ``<id>/true_pose`` (geometry_msgs/PoseStamped) per robot.
Subscribes: ``<id>/fake_base/{estop, reboot, error_code, loss_probability, latency}``
    (fault injection, as the ``fake_base`` node's private topics).
A robot whose entry is bad or whose bus never appears is reported by id and left
out; the others run.
"""
from __future__ import annotations

import argparse
import sys
from typing import List, Mapping, Tuple

import can
import rospy

from ..can.bus import describe, open_bus
from ..can.fake_base import FakeBase
from ..errors import ConfigError, OmmpError
from . import logbridge
from .base_driver_node import read_bus_params
from .fake_base_node import BaseTopics, base_config


def _start_base(entry: Mapping, bus_params: dict, data: dict, frame_id: str,
                timeout_s: float) -> Tuple[FakeBase, can.BusABC, BaseTopics]:
    if not isinstance(entry, dict) or not entry.get("id"):
        raise ConfigError(f"~robots: each entry needs an id, got {entry!r}")
    rid = str(entry["id"])
    pose = [entry.get(k, 0.0) for k in ("x", "y", "yaw")]
    config = base_config(data, pose, f"~fake_base (robot {rid})")
    params = dict(bus_params, channel=str(entry.get("channel", rid)))
    bus = open_bus(params, timeout_s=timeout_s)
    base = FakeBase(bus, config).start()
    rospy.loginfo("fake_fleet: robot %s: %s model on %s, in standby", rid, config.model, describe(params))
    return base, bus, BaseTopics(base, f"{rid}/", f"{rid}/fake_base/", frame_id)


def main() -> None:
    """Run the node."""
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args(rospy.myargv(sys.argv)[1:])
    rospy.init_node("fake_fleet")
    logbridge.attach()
    try:
        robots = rospy.get_param("~robots")
        bus_params = read_bus_params()
        if not isinstance(robots, list) or not robots:
            raise ConfigError(f"~robots must be a non-empty list of robots, got {robots!r}")
    except (KeyError, OmmpError) as err:
        logbridge.fatal("fake_fleet: %s", err)
    data = dict(rospy.get_param("~fake_base", {}) or {})
    frame_id = rospy.get_param("~frame_id", "map")
    timeout_s = float(rospy.get_param("~bus_timeout", 10.0))
    running: List[Tuple[FakeBase, can.BusABC, BaseTopics]] = []
    for entry in robots:
        try:
            running.append(_start_base(entry, bus_params, data, frame_id, timeout_s))
        except (OmmpError, TypeError, ValueError) as err:
            rospy.logerr("fake_fleet: %s; that base is left out, the others run", err)

    def shutdown() -> None:
        for base, bus, _topics in running:
            base.close()
            bus.shutdown()

    rospy.on_shutdown(shutdown)

    def publish(_event) -> None:
        stamp = rospy.Time.now()
        for _base, _bus, topics in running:
            topics.publish(stamp)

    rospy.Timer(rospy.Duration(1.0 / float(rospy.get_param("~pose_rate", 50.0))), publish)
    rospy.spin()
