"""Conversions between ROS messages and the core's value types."""
from __future__ import annotations

import math

import numpy as np
import rospy
from geometry_msgs.msg import Pose, Pose2D as Pose2DMsg, Quaternion
from nav_msgs.msg import MapMetaData, OccupancyGrid

from ..errors import MapError
from ..geometry import Pose2D
from ..gridmap import GridMap


def yaw_to_quaternion(yaw: float) -> Quaternion:
    """A rotation about z by ``yaw`` [rad]."""
    return Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0))


def quaternion_to_yaw(q: Quaternion) -> float:
    """The z rotation [rad] of a quaternion (roll and pitch ignored)."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def pose_to_msg(pose: Pose2D) -> Pose:
    """A Pose2D as a geometry_msgs/Pose (z = 0)."""
    msg = Pose()
    msg.position.x, msg.position.y = pose.x, pose.y
    msg.orientation = yaw_to_quaternion(pose.yaw)
    return msg


def pose2d_msg(pose: Pose2D) -> Pose2DMsg:
    """A Pose2D as geometry_msgs/Pose2D."""
    return Pose2DMsg(x=pose.x, y=pose.y, theta=pose.yaw)


def msg_to_pose(msg: Pose) -> Pose2D:
    """A geometry_msgs/Pose as a Pose2D (the planar part)."""
    return Pose2D(msg.position.x, msg.position.y, quaternion_to_yaw(msg.orientation))


def grid_to_msg(grid: GridMap, frame_id: str, stamp: rospy.Time) -> OccupancyGrid:
    """A GridMap as nav_msgs/OccupancyGrid (same row order, so the data is copied as is)."""
    msg = OccupancyGrid()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    msg.info = grid_info(grid, stamp)
    msg.data = grid.data.astype(np.int8).ravel().tolist()
    return msg


def grid_info(grid: GridMap, stamp: rospy.Time) -> MapMetaData:
    """The MapMetaData of a GridMap."""
    info = MapMetaData()
    info.map_load_time = stamp
    info.resolution = float(grid.resolution)
    info.width, info.height = grid.width, grid.height
    info.origin = pose_to_msg(Pose2D(*grid.origin))
    return info


def msg_to_grid(msg: OccupancyGrid, source: str = "map topic") -> GridMap:
    """A nav_msgs/OccupancyGrid as a GridMap (same row order).

    Raises:
        MapError: the cell count does not match width x height, or the grid is empty or
            its resolution not positive; the message names ``source``.
    """
    width, height = msg.info.width, msg.info.height
    if len(msg.data) != width * height:
        raise MapError(f"{source}: a {width} x {height} grid needs {width * height} cells, got {len(msg.data)}")
    data = np.asarray(msg.data, dtype=np.int8).reshape(height, width)
    origin = msg_to_pose(msg.info.origin)
    return GridMap(data=data.copy(), resolution=msg.info.resolution,
                   origin=(origin.x, origin.y, origin.yaw), source=source)
