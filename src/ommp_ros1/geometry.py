"""Small geometric value types shared by every layer."""
from __future__ import annotations

import math
from typing import NamedTuple


class Pose2D(NamedTuple):
    """A planar pose in the map frame.

    Attributes:
        x: position [m].
        y: position [m].
        yaw: heading, counter-clockwise from the x axis [rad].
    """

    x: float
    y: float
    yaw: float = 0.0


def wrap_angle(angle: float) -> float:
    """Return ``angle`` wrapped to [-pi, pi) [rad]."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
