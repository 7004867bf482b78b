"""The local planner (paper Sections II, III.D, IV): a CasADi NLP per robot.

Modules: ``config`` (LocalPlannerConfig), ``model`` (differential drive),
``nlp`` (the NLP and its solvers), ``cylinders`` (oblique-cylinder distances),
``static`` (map half-planes), ``reference`` (the tracked path), ``lanes`` (keep right of
it, opt-in), ``priority``
(weights and order), ``trigger`` (replan flag, path choice), ``plan``
(LocalPlan), ``controller`` (fallback, braking, 200 Hz wheel commands),
``planner`` (LocalPlanner.step), ``overload`` (late answers, the overload speed cap),
``sim`` (a plant for closed-loop tests),
``precompile`` (fill the jit cache: ``python -m ommp_ros1.local_planner.precompile``).
"""
from __future__ import annotations

from .config import LocalPlannerConfig
from .controller import WheelCommandSource, braking_plan, fallback_plan, solve_state
from .plan import BRAKING, EVADING, FALLBACK, OVERDUE, SOLVED, LocalPlan
from .planner import LocalPlanner
from .priority import TrajectoryObstacle, outranks, planning_order
from .reference import ReferencePath
from .trigger import ReplanTrigger, avoid_points

__all__ = [
    "BRAKING", "EVADING", "FALLBACK", "OVERDUE", "SOLVED", "LocalPlan", "LocalPlanner", "LocalPlannerConfig",
    "ReferencePath", "ReplanTrigger", "TrajectoryObstacle", "WheelCommandSource", "solve_state",
    "braking_plan", "fallback_plan", "outranks", "planning_order", "avoid_points",
]
