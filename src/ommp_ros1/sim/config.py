"""Parameters of the fleet simulator (one frozen dataclass).

Load with ``ommp_ros1.config.from_dict(SimConfig, data, "sim")``;
``config/sim.yaml`` holds the defaults. The planners keep their own
configurations (``GlobalPlannerConfig``, ``LocalPlannerConfig``); the simulator
only overrides their robot radius with the scenario's.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

PRIORITIES = ("remaining", "id")
BUDGETS = ("iterations", "wall")


@dataclass(frozen=True)
class SimConfig:
    """How a run is simulated, judged and stopped.

    Attributes:
        max_time_s: simulated time after which the run stops [s].
        sample_period_s: spacing of the rows of trajectories.csv [s] (<= 0.05,
            a multiple of the control period).
        comm_radius_m: robots see the neighbours within this distance; None takes
            the local planner's ``barrier.radius_m``. (The paper's R = 1.5 m is
            shorter than two braking distances at 2 m/s, 2 x 1.33 m, so two robots
            meeting head-on could not stop in time; see the README.)
        message_delay_periods: neighbours' trajectories arrive this many planning
            periods late (1: as over ROS, published after the solve).
        priority: ``remaining`` (the paper: longer remaining path first) or
            ``id`` (fixed order by position in the robots file, for comparison).
        replan: False switches Algorithm 3 off (``--no-replan``).
        replan_cooldown_s: a robot asks the global planner at most this often [s].
        replan_min_remaining_m: no replanning with less than this left to drive [m]:
            near its goal a detour cannot pay off, and a new path of a few
            centimetres from a moving robot leaves it no room to stop. A robot
            whose flag a stall raised replans however near it is.
        parked_margin_m: a robot parked at its goal is a closed disc of two radii
            plus this [m] in every replan: 0.05 let paths graze d0 and robots stood
            beside parked ones (random-16); 0.3 closed the way to goals behind
            warehouse-32's staging rows.
        arrival_tolerance_m: a robot has arrived within this distance of its goal [m] ...
        arrival_speed_mps: ... with both wheels slower than this [m/s].
        stall_time_s: no robot's distance to its goal dropping by ``progress_min_m``,
            and no robot arriving, for this long stops the run as a deadlock or livelock [s].
        progress_min_m: the drop that counts as progress [m].
        progress_cell_m: cell of the geodesic distance field that measures progress [m].
        yielding: the yielding rule of ``yielding.py`` (beyond the paper) is on.
        yield_after_s: a robot that made no progress for this long, blocked by a
            stalled higher-priority neighbour, moves out of its way [s].
        make_way: the make-way rule of ``make_way.py`` (beyond the paper) is on: a
            robot parked at its goal steps aside for a robot it shuts in.
        make_way_after_s: a robot that made no progress for this long is checked
            for parked robots shutting it in (and again at most this often) [s].
        make_way_detour_m: they shut it in if the way round them is this much
            longer than the way through them [m], or there is none.
        make_way_max_s: a robot away from its goal goes back after this long,
            whoever still wants to pass [s].
        limit_tolerance: relative slack of the wheel-limit checks (rounding).
        solve_budget: ``iterations`` (repeatable: a solve is limited by its solver's
            ``max_iter`` only, never judged late by the wall clock) or ``wall`` (the
            node's 0.2 s wall-clock limit; a loaded machine changes the run).
        workers: processes that solve the local planners, this one included; 0 = one
            per core, with at least 4 robots each; 1 = all in this process. The
            trajectories are the same for any value. Without message delay the
            solves depend on each other and run in this process.
    """

    max_time_s: float = 120.0
    sample_period_s: float = 0.05
    comm_radius_m: Optional[float] = None
    message_delay_periods: int = 1
    priority: str = "remaining"
    replan: bool = True
    replan_cooldown_s: float = 2.0
    replan_min_remaining_m: float = 3.0
    parked_margin_m: float = 0.15
    arrival_tolerance_m: float = 0.15
    arrival_speed_mps: float = 0.1
    stall_time_s: float = 15.0
    progress_min_m: float = 0.2
    progress_cell_m: float = 0.2
    yielding: bool = False
    yield_after_s: float = 4.0
    make_way: bool = False
    make_way_after_s: float = 4.0
    make_way_detour_m: float = 5.0
    make_way_max_s: float = 60.0
    limit_tolerance: float = 1e-6
    solve_budget: str = "iterations"
    workers: int = 0

    def validate(self) -> None:
        """Raise ValueError on values the simulator cannot use."""
        if not self.max_time_s > 0:
            raise ValueError(f"max_time_s must be > 0, got {self.max_time_s}")
        if not 0 < self.sample_period_s <= 0.05:
            raise ValueError(f"sample_period_s must lie in (0, 0.05], got {self.sample_period_s}")
        if self.comm_radius_m is not None and not self.comm_radius_m > 0:
            raise ValueError(f"comm_radius_m must be > 0 or null, got {self.comm_radius_m}")
        if self.message_delay_periods < 0:
            raise ValueError(f"message_delay_periods must be >= 0, got {self.message_delay_periods}")
        if self.priority not in PRIORITIES:
            raise ValueError(f"priority must be one of {', '.join(PRIORITIES)}, got {self.priority!r}")
        for name in ("replan_cooldown_s", "replan_min_remaining_m", "arrival_tolerance_m", "arrival_speed_mps", "stall_time_s",
                     "progress_min_m", "progress_cell_m", "yield_after_s", "parked_margin_m",
                     "make_way_after_s", "make_way_detour_m", "make_way_max_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        if self.solve_budget not in BUDGETS:
            raise ValueError(f"solve_budget must be one of {', '.join(BUDGETS)}, got {self.solve_budget!r}")
        if self.workers < 0:
            raise ValueError(f"workers must be >= 0 (0 = one per core), got {self.workers}")
        if self.limit_tolerance < 0:
            raise ValueError(f"limit_tolerance must be >= 0, got {self.limit_tolerance}")
