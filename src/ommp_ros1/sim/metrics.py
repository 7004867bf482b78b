"""What a run is judged by: arrivals, separations, obstacle contact, limits, lower bounds.

``SafetyMonitor`` is fed every control tick (5 ms) with all robots' positions,
so the smallest separation and any contact are found between the samples of
trajectories.csv too. ``rest_to_rest_s`` is the lower bound of a robot's
arrival time: its path driven from rest to rest at the speed limit with the
acceleration ramps (the issue's 2 m/s and 1.5 m/s^2).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence

import numpy as np

from ..gridmap import GridMap

_CONTACT_TOL_M = 1e-3  # overlaps below a millimetre are rounding, not contact


def rest_to_rest_s(length_m: float, v_max_mps: float = 2.0, a_max_mps2: float = 1.5) -> float:
    """Shortest time [s] to drive ``length_m`` [m] from rest to rest (trapezoid or triangle)."""
    if length_m <= 0:
        return 0.0
    ramp_m = v_max_mps * v_max_mps / a_max_mps2  # accelerating plus braking distance
    if length_m >= ramp_m:
        return length_m / v_max_mps + v_max_mps / a_max_mps2
    return 2.0 * math.sqrt(length_m / a_max_mps2)


def polyline_length(xy: np.ndarray) -> float:
    """Length [m] of a polyline (n, 2)."""
    xy = np.asarray(xy, dtype=float)
    return float(np.sum(np.hypot(*np.diff(xy, axis=0).T))) if len(xy) > 1 else 0.0


def quantiles_ms(times_s: Sequence[float]) -> Dict[str, Optional[float]]:
    """{"median", "p95", "max"} of solve times, in milliseconds (None when there are none)."""
    if len(times_s) == 0:
        return {"median": None, "p95": None, "max": None}
    ms = np.asarray(times_s, dtype=float) * 1e3
    return {"median": round(float(np.median(ms)), 3), "p95": round(float(np.percentile(ms, 95)), 3),
            "max": round(float(np.max(ms)), 3)}


@dataclass
class Contact:
    """A collision (two discs) or an obstacle contact (one disc and the map); depth is the deepest."""

    t: float
    robots: List[str]
    x: float
    y: float
    depth_m: float


@dataclass
class SafetyMonitor:
    """Smallest separation, robot-robot collisions and obstacle contacts of a run.

    Args:
        ids: robot ids, in the order positions are given.
        radius_m: robot radius [m].
        grid: the map (obstacle contacts).
    """

    ids: Sequence[str]
    radius_m: float
    grid: GridMap
    min_separation_m: float = math.inf
    window_min_m: float = math.inf
    collisions: List[Contact] = field(default_factory=list)
    obstacle_contacts: List[Contact] = field(default_factory=list)
    _touching: dict = field(default_factory=dict)
    _on_obstacle: set = field(default_factory=set)

    def tick(self, t: float, xy: np.ndarray) -> None:
        """Check all robots at ``t`` [s]; ``xy`` is (n, 2) [m]."""
        self._pairs(t, xy)
        self._obstacles(t, xy)

    def take_window(self) -> float:
        """Smallest separation [m] since the last call (the per-sample curve)."""
        out, self.window_min_m = self.window_min_m, math.inf
        return out

    def _pairs(self, t: float, xy: np.ndarray) -> None:
        if len(xy) < 2:
            return
        d2 = np.sum((xy[:, None, :] - xy[None, :, :]) ** 2, axis=2)
        np.fill_diagonal(d2, np.inf)
        smallest = math.sqrt(float(np.min(d2)))
        self.min_separation_m = min(self.min_separation_m, smallest)
        self.window_min_m = min(self.window_min_m, smallest)
        limit = 2 * self.radius_m - _CONTACT_TOL_M
        close = set()
        if smallest < limit:
            for i, j in zip(*np.nonzero(np.triu(d2 < limit * limit, 1))):
                close.add((int(i), int(j)))
        ongoing = {}
        for i, j in close:
            depth = 2 * self.radius_m - math.sqrt(float(d2[i, j]))
            contact = self._touching.get((i, j))
            if contact is None:  # a new contact, not the same one continuing
                mid = 0.5 * (xy[i] + xy[j])
                contact = Contact(t, [self.ids[i], self.ids[j]], float(mid[0]), float(mid[1]), depth)
                self.collisions.append(contact)
            contact.depth_m = max(contact.depth_m, depth)
            ongoing[(i, j)] = contact
        self._touching = ongoing

    def _obstacles(self, t: float, xy: np.ndarray) -> None:
        rows, cols = self.grid.world_to_cell(xy[:, 0], xy[:, 1])
        inside = self.grid.in_bounds(rows, cols)
        clear = np.zeros(len(xy))
        clear[inside] = self.grid.clearance[rows[inside], cols[inside]]
        touching = set()
        # The field never over-states clearance; confirm suspects with the exact distance.
        for i in np.nonzero(clear < self.radius_m)[0]:
            exact = self.grid.clearance_at(float(xy[i, 0]), float(xy[i, 1]), self.radius_m)
            if exact < self.radius_m - _CONTACT_TOL_M:
                touching.add(int(i))
                if int(i) not in self._on_obstacle:
                    self.obstacle_contacts.append(Contact(t, [self.ids[i]], float(xy[i, 0]), float(xy[i, 1]),
                                                          self.radius_m - exact))
        self._on_obstacle = touching


def lower_bound_s(robot, v_max_mps: float = 2.0, a_max_mps2: float = 1.5) -> Optional[float]:
    """A robot's rest-to-rest lower bound [s] over its shortest planned path (None if unplanned)."""
    if robot.shortest_m is None:
        return None
    return rest_to_rest_s(robot.shortest_m, v_max_mps, a_max_mps2)


def robot_entry(robot) -> Dict[str, object]:
    """The summary's entry of one robot."""
    def pose(p):
        return [round(p.x, 3), round(p.y, 3), round(p.yaw, 4)]
    return {"id": robot.id, "start": pose(robot.spec.start), "goal": pose(robot.spec.goal),
            "reached": robot.arrived_at is not None,
            "arrival_s": None if robot.arrived_at is None else round(robot.arrived_at, 3),
            "path_length_m": None if robot.path_length_m is None else round(robot.path_length_m, 3),
            "replans": robot.replans}


def build_summary(result, wall_s: Optional[float] = None) -> Dict[str, object]:
    """The summary.json document of a run (``result`` is a ``fleet.SimResult``)."""
    robots = result.robots
    arrivals = [r.arrived_at for r in robots]
    everyone = all(a is not None for a in arrivals)
    solve = [s for r in robots for s in r.solve_s]
    sep = result.safety.min_separation_m
    return {
        "scenario": result.scenario.name,
        "map": result.scenario.map_path,
        "robot_radius": result.scenario.robot_radius,
        "robots": [robot_entry(r) for r in robots],
        "makespan_s": round(max(arrivals), 3) if everyone else None,
        "sum_of_arrival_s": round(sum(arrivals), 3) if everyone else None,
        "min_separation_m": round(sep, 4) if math.isfinite(sep) else None,
        "collisions": len(result.safety.collisions),
        "deadlock": result.deadlock,
        "solve_ms": quantiles_ms(solve),
        "fallbacks": sum(r.fallbacks for r in robots),
        "wall_s": round(result.wall_s if wall_s is None else wall_s, 3),
        "stop_reason": result.stop_reason,
    }


def figures(result) -> Dict[str, object]:
    """Extra figures the benchmarks compare (beyond summary.json)."""
    robots = result.robots
    bounds = [lower_bound_s(r) for r in robots]
    arrivals = [r.arrived_at for r in robots]
    longest = max(range(len(robots)), key=lambda i: robots[i].shortest_m or 0.0)
    everyone = all(a is not None for a in arrivals) and all(b is not None for b in bounds)
    return {
        "robots": len(robots),
        "arrived": sum(a is not None for a in arrivals),
        "simulated_s": round(result.end_time_s, 3),
        "wall_s": round(result.wall_s, 3),
        "plan_wall_s": round(result.plan_wall_s, 3),
        "makespan_over_bound": round(max(arrivals) / bounds[longest], 4) if everyone else None,
        "sum_over_bounds": round(sum(arrivals) / sum(bounds), 4) if everyone else None,
        "speed_excess": sum(r.plant.speed_excess for r in robots),
        "accel_excess": sum(r.plant.accel_excess for r in robots),
        "obstacle_contacts": len(result.safety.obstacle_contacts),
        "replans_taken": sum(r.replans for r in robots),
        "replan_flags": sum(r.flags for r in robots),
    }
