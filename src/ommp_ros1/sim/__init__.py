"""The ROS-free fleet simulator behind ``python -m ommp_ros1 sim`` (paper Section V).

Modules: ``config`` (SimConfig), ``plant`` (a differential-drive base with wheel
limits, stepped at the command rate), ``fleet`` (the lockstep run: global
planner, one local planner per robot, plants, delayed neighbour messages),
``deadlock`` (progress field, stall detection, the yielding rule), ``metrics``
(makespan, arrival sums, separations, limit checks, lower bounds), ``output``
(trajectories.csv, summary.json), ``plots`` (PNG figures and the GIF).
"""
from __future__ import annotations

from .config import SimConfig

__all__ = ["SimConfig"]
