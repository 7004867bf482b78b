"""``map_node``: load a scenario's map and publish it latched, as map_server does.

Parameters:
    ~map (str): map_server YAML file; or
    ~scenario (str): a shipped scenario name (used when ~map is empty).
    ~frame_id (str, default "map"): frame of the published grid.
Publishes (latched):
    map (nav_msgs/OccupancyGrid), map_metadata (nav_msgs/MapMetaData).
A map that cannot be loaded ends the node with a fatal log naming the file and
a non-zero exit status; nothing is published half-loaded.
"""
from __future__ import annotations


import rospy
from nav_msgs.msg import MapMetaData, OccupancyGrid

from ..errors import OmmpError
from ..mapfile import load_map
from ..scenario import shipped_paths
from . import logbridge
from .conversions import grid_info, grid_to_msg


def main() -> None:
    """Run the node."""
    rospy.init_node("map_node")
    logbridge.attach()
    path = rospy.get_param("~map", "") or ""
    frame_id = rospy.get_param("~frame_id", "map")
    try:
        if not path:
            path = str(shipped_paths(rospy.get_param("~scenario", "warehouse"))[0])
        grid = load_map(path)
    except OmmpError as err:
        logbridge.fatal("map_node: %s", err)
    stamp = rospy.Time.now()
    rospy.Publisher("map_metadata", MapMetaData, queue_size=1, latch=True).publish(grid_info(grid, stamp))
    rospy.Publisher("map", OccupancyGrid, queue_size=1, latch=True).publish(grid_to_msg(grid, frame_id, stamp))
    rospy.loginfo("map_node: published %s (%d x %d cells at %.3f m)", path, grid.width, grid.height,
                  grid.resolution)
    rospy.spin()
