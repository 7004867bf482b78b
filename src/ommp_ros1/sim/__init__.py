"""The ROS-free fleet simulator behind ``python -m ommp_ros1 sim`` (paper Section V).

Modules: ``config`` (SimConfig), ``plant`` (a differential-drive base with wheel
limits, stepped at the command rate), ``fleet`` (the lockstep run: global
planner, one local planner per robot, plants, delayed neighbour messages),
``robot`` (one robot's bookkeeping), ``parallel`` (solves on worker
processes), ``deadlock`` (progress field, stall detection), the rules beyond
the paper ``yielding`` and ``make_way`` with the refuges they send robots to
(``refuge``), ``metrics`` (makespan, arrival sums, separations, limit checks,
lower bounds), ``output`` (trajectories.csv, summary.json), ``plots`` (PNG
figures and the GIF), ``run`` (a run with its outputs).
"""
from __future__ import annotations

from .config import SimConfig

__all__ = ["SimConfig"]
