"""One simulated robot: its task, plant, local planner, command source and bookkeeping."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np

from ..global_planner import GlobalPath
from ..local_planner import SOLVED, LocalPlan, LocalPlanner, ReferencePath, TrajectoryObstacle, WheelCommandSource
from ..local_planner.lanes import Lanes
from ..scenario import RobotSpec
from .plant import Plant

PARKED_HOLD_S = 1.5  # a parked robot publishes a still trajectory over one horizon [s] (held after)


@dataclass
class ReplanEvent:
    """One answer of the global planner to a raised flag (Algorithm 3).

    Attributes:
        t: when the answer arrived [s].
        robot: who asked.
        reason: why the flag rose (the trigger's reason).
        used_new: the travel-time choice took the new path.
        t_new_s, t_old_s: the two estimated travel times [s] (None if planning failed).
        new_length_m: length of the new path [m] (None if planning failed).
        error: the planner's error message, if it failed.
    """

    t: float
    robot: str
    reason: str
    used_new: bool
    t_new_s: Optional[float] = None
    t_old_s: Optional[float] = None
    new_length_m: Optional[float] = None
    error: str = ""


@dataclass
class SimRobot:
    """Everything the fleet keeps about one robot."""

    spec: RobotSpec
    index: int
    plant: Plant
    planner: LocalPlanner  # or a parallel.RemotePlanner standing for one in a worker process
    source: WheelCommandSource
    lanes: Optional[Lanes] = None  # the line its local planner tracks (None: the path itself)
    path: Optional[GlobalPath] = None
    reference: Optional[ReferencePath] = None
    lane: Optional[ReferencePath] = None  # what it tracks along ``reference`` (lanes.keep_right)
    path_length_m: Optional[float] = None
    shortest_m: Optional[float] = None
    plan_error: str = ""
    arrived_at: Optional[float] = None
    last_plan: Optional[LocalPlan] = None
    replans: int = 0
    flags: int = 0  # times the replan flag rose
    flag_up: bool = False
    last_request: float = -math.inf
    solve_s: List[float] = field(default_factory=list)
    fallbacks: int = 0
    waiting: bool = False  # parked at a refuge, off its goal (``make_way.py``)
    _weight_at: tuple = field(default=(None, None, None), repr=False)  # (reference, x, y) of the cached weight
    _weight: float = field(default=0.0, repr=False)

    @property
    def id(self) -> str:
        return self.spec.id

    @property
    def active(self) -> bool:
        """Still driving: planned, not yet arrived and not waiting at a refuge."""
        return self.reference is not None and self.arrived_at is None and not self.waiting

    @property
    def xy(self) -> np.ndarray:
        return self.plant.state[:2]

    def weight(self) -> float:
        """Remaining length of the tracked line [m], the priority the local planner uses.

        Kept until the robot moves or its path changes: a period asks for it once per
        neighbour pair, and each projection scans the whole path.
        """
        if self.reference is None:
            return 0.0
        ref, x, y = self._weight_at
        if ref is not self.lane or x != self.plant.state[0] or y != self.plant.state[1]:
            self._weight = self.lane.remaining(self.xy)
            self._weight_at = (self.lane, float(self.plant.state[0]), float(self.plant.state[1]))
        return self._weight

    def follow(self, path: GlobalPath) -> None:
        """Track ``path`` from now on."""
        self.path = path
        self.reference = ReferencePath.from_arrays(path.xy, path.s, what=f"robot {self.id} path")
        self.lane = self.lanes.of(self.reference) if self.lanes is not None else self.reference

    def parked_obstacle(self, now: float, radius_m: float) -> TrajectoryObstacle:
        """A robot that does not drive (arrived, waiting, or never planned) as a fixed obstacle.

        Its weight is None, so every robot treats it as higher priority and goes
        around it; with a real weight (about 0 at its goal) everyone would ignore it.
        """
        xy = np.repeat(self.xy[None, :], 2, axis=0)
        return TrajectoryObstacle(self.id, np.array([now, now + PARKED_HOLD_S]), xy, radius_m, None, None)

    def published(self, plan: LocalPlan, radius_m: float, speed_mps: float) -> TrajectoryObstacle:
        """What this robot publishes after a solve: its plan, weight, the line it tracks ahead (its
        path's part that the replan trigger compares, Algorithm 2) and whether it was solved."""
        s_now = self.lane.project(self.xy)[0][0]
        reach = s_now + 2 * speed_mps * (plan.end_time - plan.times[0])
        ahead = (self.lane.s >= s_now) & (self.lane.s <= reach)
        path = self.lane.xy[ahead]
        return TrajectoryObstacle(self.id, plan.times, plan.states[:, :2], radius_m, plan.weight,
                                  path if len(path) else None, committed=plan.status == SOLVED,
                                  state0=plan.states[0].copy())
