"""The global planner (paper Section III.C-III.E): AGS, NURBS fitting, distance table, replanning,
and (fleet.py, blockers.py) the fleet loop that plans around robots that will not move.

``GlobalPlanner`` (planner.py) is the entry point; see each module's docstring.
"""
from __future__ import annotations

from .blockers import Blocker, BlockerTracker
from .config import AgsConfig, FitConfig, GlobalPlannerConfig, OneWayConfig, ReplanConfig
from .distance_table import DistanceTable, neighbour_sets, squared_distances
from .planner import GlobalPath, GlobalPlanner
from .replanning import TravelTimeChoice, avoid_cost, choose_path, optimised_time

__all__ = [
    "AgsConfig", "FitConfig", "GlobalPlannerConfig", "OneWayConfig", "ReplanConfig", "DistanceTable",
    "neighbour_sets", "squared_distances", "GlobalPath", "GlobalPlanner", "TravelTimeChoice",
    "avoid_cost", "choose_path", "optimised_time", "Blocker", "BlockerTracker",
]
