"""A ROS-free closed-loop simulator of robots running the local planner.

Each robot has a :class:`LocalPlanner`, a :class:`WheelCommandSource` and a
plant (:func:`model.simulate`: wheel speeds follow the commands). Every solve
period the robots plan in priority order (highest weight first, ties by id),
each seeing the fresh plans of those before it, as the paper's negotiation
does; then the plant runs at the control rate. The log holds every control
tick (5 ms at 200 Hz), so distances and limits can be checked between
matching points. Its planners run without the wall-clock solve limit
(:func:`config.without_time_limit`), so a run does not depend on the machine's load.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence

import numpy as np

from ..gridmap import GridMap
from .config import LocalPlannerConfig, without_time_limit
from .controller import WheelCommandSource
from .model import simulate
from .plan import LocalPlan
from .planner import LocalPlanner
from .priority import TrajectoryObstacle, planning_order
from .reference import ReferencePath


@dataclass
class SimRobot:
    """One simulated robot; ``log`` rows are [t, x, y, v_r, v_l, theta]."""

    id: str
    state: np.ndarray
    reference: ReferencePath
    planner: LocalPlanner
    source: WheelCommandSource
    plans: List[LocalPlan] = field(default_factory=list)
    log: List[np.ndarray] = field(default_factory=list)

    @property
    def trace(self) -> np.ndarray:
        return np.array(self.log)


class FleetSim:
    """Robots in one map, stepped in closed loop (see module doc).

    Args:
        config: shared local planner configuration (its solve time limit is lifted).
        gridmap: map or None for open space.
    """

    def __init__(self, config: LocalPlannerConfig, gridmap: Optional[GridMap] = None) -> None:
        self.config, self.gridmap = without_time_limit(config), gridmap
        self.robots: Dict[str, SimRobot] = {}
        self.now = 0.0
        self.obstacles: Sequence[TrajectoryObstacle] = ()

    def add(self, rid: str, state, path_xy) -> SimRobot:
        """Add a robot at ``state`` [x, y, v_r, v_l, theta] following the polyline ``path_xy``."""
        robot = SimRobot(rid, np.asarray(state, dtype=float), ReferencePath.from_arrays(path_xy, what=rid),
                         LocalPlanner(self.config, self.gridmap, rid), WheelCommandSource(self.config))
        robot.log.append(np.concatenate([[self.now], robot.state]))
        self.robots[rid] = robot
        return robot

    def _as_obstacle(self, robot: SimRobot, plan: LocalPlan) -> TrajectoryObstacle:
        s = robot.reference.project(robot.state[:2])[0][0]
        ahead = robot.reference.s <= s + 2 * self.config.limits.wheel_speed_mps * (plan.end_time - plan.times[0])
        path = robot.reference.xy[(robot.reference.s >= s) & ahead]
        return TrajectoryObstacle(robot.id, plan.times, plan.states[:, :2], self.config.model.robot_radius_m,
                                  plan.weight, path if len(path) else None)

    def plan_all(self) -> None:
        """One solve period: every robot plans, in priority order."""
        weights = {rid: r.reference.remaining(r.state[:2]) for rid, r in self.robots.items()}
        fresh: Dict[str, TrajectoryObstacle] = {}
        for rid in planning_order(weights):
            robot = self.robots[rid]
            others = [fresh[o] if o in fresh else self._stale(o) for o in self.robots if o != rid]
            others = [o for o in others if o is not None]
            plan = robot.planner.step(self.now, robot.state, robot.reference, others, self.obstacles)
            robot.plans.append(plan)
            robot.source.set_plan(plan)
            fresh[rid] = self._as_obstacle(robot, plan)

    def _stale(self, rid: str) -> Optional[TrajectoryObstacle]:
        robot = self.robots[rid]
        return self._as_obstacle(robot, robot.plans[-1]) if robot.plans else None

    def advance(self, duration_s: float) -> None:
        """Run the plant for ``duration_s`` at the control rate."""
        h = 1.0 / self.config.horizon.control_hz
        for _ in range(int(round(duration_s / h))):
            for robot in self.robots.values():
                vr, vl = robot.source.command(self.now)
                robot.state = simulate(robot.state, vr, vl, h, self.config.model)
            self.now += h
            for robot in self.robots.values():
                robot.log.append(np.concatenate([[self.now], robot.state]))

    def run(self, duration_s: float) -> None:
        """Plan and drive for ``duration_s`` [s]."""
        period = 1.0 / self.config.horizon.solve_hz
        for _ in range(int(round(duration_s / period))):
            self.plan_all()
            self.advance(period)


def min_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Smallest centre distance [m] between two logs sampled at the same ticks."""
    return float(np.min(np.hypot(a[:, 1] - b[:, 1], a[:, 2] - b[:, 2])))
