"""Configuration of the local planner (one frozen dataclass, nested groups).

Defaults are the paper's values where the paper gives one (Table 1: axle track,
wheel radius, speed limit; Table 2: matching points, solving and control
frequency, acceleration limit, solve time limit, forward search distance).
Values the paper leaves open (R_l, R, gamma, c0..c2, cost weights) are chosen so
that the closed-loop tests and the benchmark pass; each is documented here.

Load with ``ommp_ros1.config.from_dict(LocalPlannerConfig, data, "local_planner")``;
``config/local_planner.yaml`` holds the same values.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Tuple

SOLVERS = ("fatrop", "ipopt")


@dataclass(frozen=True)
class ModelConfig:
    """Differential-drive robot (paper Eq. 1, Table 1)."""

    axle_track_m: float = 0.45  # l_w
    wheel_radius_m: float = 0.0875  # r (only converts to wheel angular units)
    robot_radius_m: float = 0.3  # disc that covers the 0.52 m x 0.45 m base

    def validate(self) -> None:
        for name in ("axle_track_m", "wheel_radius_m", "robot_radius_m"):
            if not getattr(self, name) > 0:
                raise ValueError(f"model.{name} must be positive")


@dataclass(frozen=True)
class LimitsConfig:
    """Table 2. The acceleration limit is the wheel's *linear* acceleration."""

    wheel_speed_mps: float = 2.0  # |v_r|, |v_l| <= v_lim
    wheel_accel_mps2: float = 1.5  # |dv_r/dt|, |dv_l/dt| <= a_limit
    allow_reverse: bool = True  # wheel speeds may go down to -v_lim

    def validate(self) -> None:
        if not (self.wheel_speed_mps > 0 and self.wheel_accel_mps2 > 0):
            raise ValueError("limits must be positive")


@dataclass(frozen=True)
class HorizonConfig:
    """Matching points and timing (Table 2, Algorithm 1)."""

    matching_points: int = 15  # N
    step_s: float = 0.1  # time between matching points (horizon N * step_s)
    solve_hz: float = 20.0  # f_sol
    control_hz: float = 200.0  # f_con
    solve_time_limit_s: float = 0.2  # t_lim: a later answer is discarded
    forward_search_m: float = 1.5  # dis_f: the local goal lies this far beyond the horizon's reach

    def validate(self) -> None:
        if self.matching_points < 2:
            raise ValueError("horizon.matching_points must be >= 2")
        if not (self.step_s > 0 and self.solve_hz > 0 and self.control_hz > 0):
            raise ValueError("horizon times and rates must be positive")
        if self.solve_time_limit_s <= 0 or self.forward_search_m <= 0:
            raise ValueError("horizon.solve_time_limit_s and forward_search_m must be positive")


@dataclass(frozen=True)
class WeightsConfig:
    """Cost terms (Section IV: time, soft terminal position, path error, effort)."""

    time: float = 1.0  # per stage, times minus the progress along the path [1/m]
    terminal: float = 20.0  # soft terminal position, times squared distance [1/m^2]
    path: float = 100.0  # lateral reference-path error, squared [1/m^2]; high: slow down, stay on path
    path_yield: float = 0.2  # factor on ``path`` while a hard obstacle's trajectory crosses the warm start
    effort: float = 0.05  # wheel accelerations, squared [s^4/m^2]
    stop: float = 20.0  # terminal wheel speeds, squared, when the local goal is the path's end [s^2/m^2]

    def validate(self) -> None:
        for name in ("time", "terminal", "path", "path_yield", "effort", "stop"):
            if getattr(self, name) < 0:
                raise ValueError(f"weights.{name} must be >= 0")


@dataclass(frozen=True)
class BarrierConfig:
    """Moving obstacles: oblique-cylinder CBF (Eq. CBFS) and the penalty Omega (Eq. 5)."""

    margin_m: float = 0.05  # d0 = robot radius + obstacle radius + margin
    gamma: float = 0.5  # discrete CBF: B(k+1) - B(k) + gamma B(k) >= 0, 0 < gamma <= 1
    hard_radius_m: float = 5.0  # R_l: neighbours closer than this are hard constraints
    radius_m: float = 8.0  # R: neighbours farther than this are ignored
    c0: float = 20.0  # Omega = c0 / (c1 r + c2) between R_l and R
    c1: float = 1.0  # [1/m]
    c2: float = 1.0
    soft_extra_m: float = 0.5  # the penalty acts where distance < d0 + soft_extra_m
    priority_hysteresis_m: float = 1.0  # a pair's order flips only beyond this weight difference
    off_plan_outranks: bool = True  # beyond the paper: off-plan neighbours outrank, failing fallbacks brake
    off_plan_hold_s: float = 1.5  # a neighbour seen off a solved plan outranks everyone this long after [s]
    # Beyond the paper: keep clear of the braking trajectory of lower-priority neighbours
    # closer than this [m] (0 = the paper's rule: ignore them). Two braking distances at 2 m/s
    # (2 x 1.33 m) plus the discs and a margin.
    guard_radius_m: float = 3.5
    # Beyond the paper, opt-in: the guard also keeps clear of where a higher neighbour this
    # robot follows (ahead, same way) would stop, so it keeps room to brake behind it.
    # Fewer collisions at 16 robots, slower and more wall contacts at 8 (README, Fleet safety).
    guard_higher: bool = False
    # Beyond the paper: when the NLP fails, it is solved again with every hard d0 scaled
    # by these factors in turn (largest first), and the first evasive plan is driven if
    # it intrudes less than the previous plan's tail and braking (() = off).
    relaxed_d0_factors: Tuple[float, ...] = (0.5, 0.0)
    # Beyond the paper: a robot that braked goes on braking while a higher neighbour within
    # guard_radius_m brakes and moves (LocalPlanner._release_held); False = off.
    hold_braking: bool = True
    # Beyond the paper: when the NLP fails, braking is chosen over the tail or the evasive plan
    # without counting the robots behind that drive this robot's way (they must keep their
    # distance and brake too; LocalPlanner._followers); False = charge braking with them.
    followers_brake: bool = True
    # Beyond the paper, opt-in: a neighbour farther than hard_radius_m is hard too if its
    # predicted positions come within this robot's full-speed reach (plus d0) inside the
    # horizon (a head-on pair at 2 m/s: from 6.75 m). Fewer collisions at 16 robots, slower
    # and the longest robot disturbed at 8 (README, Fleet safety).
    hard_within_reach: bool = False
    # Beyond the paper: at the horizon's end the robot can still brake to rest short of d0
    # from each hard obstacle's last predicted position, less the distance that obstacle
    # needs to brake from its predicted speed away from the robot (a safe following gap).
    # Without it a plan may end at d0 at full speed behind a slower robot (README, Fleet safety).
    terminal_stop: bool = True
    # Beyond the paper: from the first this many matching points the robot can brake straight
    # to rest d0 short of where each moving hard obstacle that drives away from it or is
    # about to stop (a robot ahead, a lower robot braking under the guard, a braking robot)
    # would stop if it braked now: if that one brakes, this robot learns of it a period
    # later and can still stop (LocalNlp._braking_room; 0 = off; README, Fleet safety).
    braking_room_steps: int = 0
    max_obstacles: int = 10  # K: slots in the NLP (nearest ones are kept)
    slot_buckets: Tuple[int, ...] = (0, 2, 5, 10)  # one solver per bucket, smallest that fits

    def validate(self) -> None:
        if not 0 < self.gamma <= 1:
            raise ValueError("barrier.gamma must lie in (0, 1]")
        if not 0 < self.hard_radius_m <= self.radius_m:
            raise ValueError("barrier.hard_radius_m (R_l) must be positive and <= radius_m (R)")
        if self.margin_m < 0 or self.soft_extra_m < 0 or self.priority_hysteresis_m < 0 or self.off_plan_hold_s < 0 \
                or self.guard_radius_m < 0:
            raise ValueError("barrier margins must be >= 0")
        if any(b < 0 for b in self.slot_buckets) or max(self.slot_buckets, default=-1) != self.max_obstacles:
            raise ValueError("barrier.slot_buckets must be >= 0 and end with max_obstacles")
        if self.c1 < 0 or self.c2 <= 0:
            raise ValueError("barrier.c1 must be >= 0 and c2 > 0")
        if self.braking_room_steps < 0:
            raise ValueError("barrier.braking_room_steps must be >= 0")
        if any(not 0 <= f < 1 for f in self.relaxed_d0_factors) or \
                list(self.relaxed_d0_factors) != sorted(self.relaxed_d0_factors, reverse=True):
            raise ValueError("barrier.relaxed_d0_factors must lie in [0, 1), largest first")


@dataclass(frozen=True)
class StaticConfig:
    """Map obstacles as half-planes around the horizon."""

    sectors: int = 6  # nearest obstacle cell per angular sector around each matching point
    search_radius_m: float = 1.5  # cells farther than this from a matching point are left out
    margin_m: float = 0.02  # extra clearance beyond robot radius and half a cell diagonal

    def validate(self) -> None:
        if self.sectors < 1 or self.search_radius_m <= 0 or self.margin_m < 0:
            raise ValueError("static: sectors >= 1, search_radius_m > 0, margin_m >= 0")


@dataclass(frozen=True)
class LanesConfig:
    """Beyond the paper: keep right of the global path (``lanes``); 0 = track it as the paper does."""

    offset_m: float = 0.0  # shift to the path's right [m]; half of d0 lets robots met head-on pass
    wall_gap_m: float = 0.1  # the shifted line keeps this much more than the static clearance [m]
    slope: float = 0.5  # the shift changes by at most this much per metre of path
    smooth_m: float = 0.5  # ... and is smoothed over this far either side [m]
    levels: int = 8  # shifts tried between 0 and offset_m

    def validate(self) -> None:
        if self.offset_m < 0 or self.wall_gap_m < 0 or self.smooth_m < 0 or not self.slope > 0 or self.levels < 1:
            raise ValueError("lanes: offset_m, wall_gap_m, smooth_m >= 0, slope > 0, levels >= 1")


@dataclass(frozen=True)
class SolverConfig:
    """NLP solver set-up; ``fallback`` is tried when ``name`` fails."""

    name: str = "fatrop"
    fallback: str = "ipopt"  # "" for none
    # Compile the primary solver's NLP to C once (~1 min per slot bucket) and cache the
    # library; about 2-3x faster solves (the fallback is not compiled). Off by default so tests and simulators never wait for a
    # compiler; config/local_planner.yaml (the nodes') turns it on.
    jit: bool = False
    cache_dir: str = ""  # "" = $XDG_CACHE_HOME/ommp_ros1 or ~/.cache/ommp_ros1
    max_iter: int = 100
    tolerance: float = 1e-5

    def validate(self) -> None:
        if self.name not in SOLVERS:
            raise ValueError(f"solver.name {self.name!r} unknown; valid: {', '.join(SOLVERS)}")
        if self.fallback not in SOLVERS + ("",):
            raise ValueError(f"solver.fallback {self.fallback!r} unknown; valid: {', '.join(SOLVERS)} or ''")
        if self.max_iter < 1 or not self.tolerance > 0:
            raise ValueError("solver.max_iter >= 1 and tolerance > 0")


@dataclass(frozen=True)
class TriggerConfig:
    """Replan trigger of Algorithm 2."""

    stall_time_s: float = 3.0  # no progress for this long raises the flag
    progress_min_m: float = 0.2  # ... where progress is a drop in remaining length of this much

    def validate(self) -> None:
        if not (self.stall_time_s > 0 and self.progress_min_m > 0):
            raise ValueError("trigger values must be positive")


@dataclass(frozen=True)
class OverloadConfig:
    """Beyond the paper: a robot whose solves overrun their period drives slower.

    An overloaded planner (a busy computer) drives tails and braking planned for
    where everyone was periods ago; at 2 m/s these ran robots into shelves and each
    other (8 robots over ROS on 2 cores). Over ROS stalls come in bursts, a few
    quick solves between them, so the cap holds for a time after the last stall
    rather than following a share of solves. Counted only with a finite
    ``horizon.solve_time_limit_s``: the simulator's deterministic budget has none.
    """

    speed_mps: float = 0.5  # wheel speed cap while overloaded (0 = off)
    stall_s: float = 0.1  # a solve longer than this (two periods) is a stall ...
    hold_s: float = 2.0  # ... and the cap holds this long after the last one [s]
    blind_s: float = 1.5  # an overdue plan is followed slowed this long, then braked on its path [s]

    def validate(self) -> None:
        if not self.speed_mps >= 0:
            raise ValueError(f"overload: speed_mps >= 0 required, got {self.speed_mps}")
        for name in ("stall_s", "hold_s", "blind_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"overload: {name} > 0 required, got {getattr(self, name)}")


@dataclass(frozen=True)
class LocalPlannerConfig:
    """Everything the local planner of one robot needs."""

    model: ModelConfig = field(default_factory=ModelConfig)
    limits: LimitsConfig = field(default_factory=LimitsConfig)
    horizon: HorizonConfig = field(default_factory=HorizonConfig)
    weights: WeightsConfig = field(default_factory=WeightsConfig)
    barrier: BarrierConfig = field(default_factory=BarrierConfig)
    static: StaticConfig = field(default_factory=StaticConfig)
    lanes: LanesConfig = field(default_factory=LanesConfig)
    solver: SolverConfig = field(default_factory=SolverConfig)
    trigger: TriggerConfig = field(default_factory=TriggerConfig)
    overload: OverloadConfig = field(default_factory=OverloadConfig)

    def validate(self) -> None:
        for group in (self.model, self.limits, self.horizon, self.weights, self.barrier,
                      self.static, self.lanes, self.solver, self.trigger, self.overload):
            group.validate()
        if self.horizon.solve_time_limit_s > 1.0 / self.horizon.solve_hz * 4 + 1e-9:
            raise ValueError("horizon.solve_time_limit_s must not exceed 4 solve periods")
        if not math.isclose(self.horizon.control_hz % self.horizon.solve_hz, 0.0, abs_tol=1e-9):
            raise ValueError("horizon.control_hz must be a multiple of solve_hz")
        if self.barrier.braking_room_steps > self.horizon.matching_points:
            raise ValueError("barrier.braking_room_steps must not exceed horizon.matching_points")


def without_time_limit(config: LocalPlannerConfig) -> LocalPlannerConfig:
    """``config`` for a lockstep simulator on simulated time: no wall-clock solve limit, so no
    solve is judged late (nor capped as an overrun) and a run does not depend on the machine's
    load; each solver's budget is its ``solver.max_iter`` iterations."""
    return replace(config, horizon=replace(config.horizon, solve_time_limit_s=math.inf))
