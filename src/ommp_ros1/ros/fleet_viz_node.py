"""``fleet_viz``: the fleet's rviz markers on ``fleet_markers``.

Parameters:
    ~robots (list of str), or ~robots_file (str), or ~scenario (str): which
        robots to draw (see ``fleet_spawner.fleet_robots``); ~robots_count (int)
        keeps the first N of a file or scenario.
    ~viz (dict): ``viz.VizConfig`` fields (frame_id, comm_radius_m,
        time_scale_m_per_s, rate_hz, ...); unknown keys are fatal.
Subscribes (relative to the node's namespace, the fleet's):
    <id>/state (ommp_ros1/RobotState), <id>/weighted_path (ommp_ros1/WeightedPath),
    <id>/local_trajectory (ommp_ros1/LocalTrajectory).
Publishes:
    fleet_markers (visualization_msgs/MarkerArray) at ``rate_hz``.
"""
from __future__ import annotations

import threading

import rospy
from visualization_msgs.msg import MarkerArray

from ommp_ros1.msg import LocalTrajectory, RobotState, WeightedPath

from ..config import from_dict
from ..errors import OmmpError
from . import logbridge
from .fleet_spawner import fleet_robots
from .viz import FleetView, VizConfig


class FleetViz:
    """Wires one FleetView to the fleet's topics; callbacks and the timer share a lock."""

    def __init__(self, cfg: VizConfig, robot_ids, radius: float) -> None:
        self.view = FleetView(cfg, robot_ids)
        self.lock = threading.Lock()
        self.pub = rospy.Publisher("fleet_markers", MarkerArray, queue_size=2)
        self.subs = []
        for rid in robot_ids:
            self.subs += [
                rospy.Subscriber(f"{rid}/state", RobotState, self._store, (rid, self.view.update_state),
                                 queue_size=5),
                rospy.Subscriber(f"{rid}/weighted_path", WeightedPath, self._store,
                                 (rid, self.view.update_path), queue_size=2),
                rospy.Subscriber(f"{rid}/local_trajectory", LocalTrajectory, self._store,
                                 (rid, self.view.update_trajectory), queue_size=2),
            ]
        self.timer = rospy.Timer(rospy.Duration(1.0 / cfg.rate_hz), self._publish)

    def _store(self, msg, args) -> None:
        rid, update = args
        with self.lock:
            update(rid, msg)

    def _publish(self, _event) -> None:
        with self.lock:
            array = self.view.markers(rospy.Time.now())
        if array.markers:
            self.pub.publish(array)


def main() -> None:
    """Run the node."""
    rospy.init_node("fleet_viz")
    logbridge.attach()
    try:
        cfg = from_dict(VizConfig, rospy.get_param("~viz", {}), "fleet_viz.viz")
        robots, radius = fleet_robots()
        if "robot_radius_m" not in rospy.get_param("~viz", {}):
            cfg = VizConfig(**{**cfg.__dict__, "robot_radius_m": radius})
    except OmmpError as err:
        logbridge.fatal("fleet_viz: %s", err)
    FleetViz(cfg, [r.id for r in robots], radius)
    rospy.loginfo("fleet_viz: drawing %d robots (%s) on %s", len(robots),
                  ", ".join(r.id for r in robots), rospy.resolve_name("fleet_markers"))
    rospy.spin()
