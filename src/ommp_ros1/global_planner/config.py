"""Parameters of the global planner (paper Section III.C-III.E), as frozen dataclasses.

Load them with ``ommp_ros1.config.from_dict(GlobalPlannerConfig, data, "global_planner")``;
``config/global_planner.yaml`` holds the defaults. Distances are in metres, costs are
dimensionless multipliers of a cell's base travel cost (1 for a free cell).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

SEARCH_MODES = ("penalty", "closed")


@dataclass(frozen=True)
class AgsConfig:
    """Augmented Graph Search.

    Attributes:
        order: number of searches; order 1 is plain A*, each higher order penalises
            the turning points of every lower order (the paper's figure uses 4).
        penalty_radius_m: radius of the penalised disc around each turning point [m].
        penalty_cost: cost multiplier of a cell inside a penalised disc, used where the
            discs as hard virtual obstacles would cut the start off the goal or force
            a long detour (1 = no soft fallback).
        max_detour: a higher order may be at most this share longer than order 1;
            a longer one keeps the previous order's path.
        heuristic_weight: A* heuristic inflation (1.0 = optimal A*; above 1 trades path
            length, at most by this factor, for fewer expansions).
        window_margin_m: searches run inside the bounding box of start and goal (order 1)
            or of the order-1 path (higher orders) grown by this margin [m]; order 1
            falls back to the whole map when the box holds no path.
        coarsen: search on blocks of coarsen x coarsen cells (a block is free iff all
            its cells are), ~coarsen² fewer nodes; a robot whose start or goal block
            is not free, or not connected, is searched on the full grid. Fitting and
            collision checking always use the full grid. 1 = search every cell.
    """

    order: int = 4
    penalty_radius_m: float = 0.2
    penalty_cost: float = 5.0
    max_detour: float = 0.05
    heuristic_weight: float = 1.0
    window_margin_m: float = 3.0
    coarsen: int = 2

    def validate(self) -> None:
        """Raise ValueError on values the search cannot use."""
        if self.order < 1:
            raise ValueError(f"order must be >= 1, got {self.order}")
        if self.penalty_radius_m < 0:
            raise ValueError(f"penalty_radius_m must be >= 0, got {self.penalty_radius_m}")
        if not 1.0 <= self.penalty_cost <= 100000.0:
            raise ValueError(f"penalty_cost must lie in [1, 100000], got {self.penalty_cost}")
        if not 0.0 <= self.max_detour <= 1.0:
            raise ValueError(f"max_detour must lie in [0, 1], got {self.max_detour}")
        if not 1.0 <= self.heuristic_weight <= 5.0:
            raise ValueError(f"heuristic_weight must lie in [1, 5], got {self.heuristic_weight}")
        if self.window_margin_m < 0:
            raise ValueError(f"window_margin_m must be >= 0, got {self.window_margin_m}")
        if not 1 <= self.coarsen <= 8:
            raise ValueError(f"coarsen must lie in [1, 8], got {self.coarsen}")


@dataclass(frozen=True)
class FitConfig:
    """NURBS fitting with continuous collision checking.

    Attributes:
        degree: curve degree (clamped knot vector).
        max_rounds: midpoint-insertion rounds before fitting gives up (FitError).
        sample_spacing_m: largest spacing of the returned samples [m] (<= 0.05).
        key_tolerance_cells: the first fit points are the AGS path's Douglas-Peucker
            vertices within this many cells (0 = every turning point).
        check_step_cells: first sampling step of the collision check, in cells; spans
            are sampled finer until no gap exceeds 0.9 cell, so that every cell the
            curve crosses is visited.
    """

    degree: int = 3
    max_rounds: int = 12
    sample_spacing_m: float = 0.05
    key_tolerance_cells: float = 1.0
    check_step_cells: float = 0.5

    def validate(self) -> None:
        """Raise ValueError on values the fitter cannot use."""
        if not 1 <= self.degree <= 5:
            raise ValueError(f"degree must lie in [1, 5], got {self.degree}")
        if self.max_rounds < 1:
            raise ValueError(f"max_rounds must be >= 1, got {self.max_rounds}")
        if not 0.0 < self.sample_spacing_m <= 0.05:
            raise ValueError(f"sample_spacing_m must lie in (0, 0.05], got {self.sample_spacing_m}")
        if not 0.0 <= self.key_tolerance_cells <= 10.0:
            raise ValueError(f"key_tolerance_cells must lie in [0, 10], got {self.key_tolerance_cells}")
        if not 0.0 < self.check_step_cells <= 0.9:
            raise ValueError(f"check_step_cells must lie in (0, 0.9], got {self.check_step_cells}")


@dataclass(frozen=True)
class ReplanConfig:
    """Replanning around the regions other robots will occupy (Algorithm 3).

    The paper gives only the region cost; the fields after ``region_radius_m`` are
    ours (the paper's local trajectory runs to its local goal in a free time, ours
    spans a fixed horizon, and the paper does not handle robots that stop for good).

    Attributes:
        mode: ``penalty`` (cells of the regions cost ``region_cost``, the paper's
            heuristic value 10000) or ``closed`` (they are obstacles for this search).
        region_cost: cost multiplier of a region cell in ``penalty`` mode.
        region_radius_m: radius of the disc marked around each region point [m]
            (default: two robot radii, the footprint another robot blocks).
        lookahead_m: S_pred, the length of path ahead the local plan aims at (its
            horizon's reach, 2 m/s x 15 x 0.1 s, plus the forward search 1.5 m) [m].
        t_opti_cap_s: T_opti of a robot whose local plan makes no progress at all [s].
        trajectory_timeout_s: a local trajectory older than this (receipt time against
            the robot's latest state) no longer gives the pace along the path [s].
        pace_window_s: without a fresh trajectory, the pace is the robot's progress
            along its path over this many seconds of states [s].
        blocked_after_s: a robot whose state has been STOPPED or FAILED this long is,
            like an unresponsive one, a closed region in the others' replans; a
            blocker this old (an unresponsive one: since its last state) reroutes
            the robots whose paths run through it without their request [s].
        blocker_margin_m: a blocked robot's closed disc has radius two robot radii
            plus this margin [m].
    """

    mode: str = "penalty"
    region_cost: float = 10000.0
    region_radius_m: float = 0.7
    lookahead_m: float = 4.5
    t_opti_cap_s: float = 600.0
    trajectory_timeout_s: float = 1.0
    pace_window_s: float = 3.0
    blocked_after_s: float = 3.0
    blocker_margin_m: float = 0.05

    def validate(self) -> None:
        """Raise ValueError on values the replanner cannot use."""
        if self.mode not in SEARCH_MODES:
            raise ValueError(f"mode must be one of {', '.join(SEARCH_MODES)}, got {self.mode!r}")
        if not 1.0 <= self.region_cost <= 100000.0:
            raise ValueError(f"region_cost must lie in [1, 100000], got {self.region_cost}")
        if self.region_radius_m < 0:
            raise ValueError(f"region_radius_m must be >= 0, got {self.region_radius_m}")
        for name in ("lookahead_m", "t_opti_cap_s", "trajectory_timeout_s", "pace_window_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        if self.blocked_after_s < 0:
            raise ValueError(f"blocked_after_s must be >= 0, got {self.blocked_after_s}")
        if self.blocker_margin_m < 0:
            raise ValueError(f"blocker_margin_m must be >= 0, got {self.blocker_margin_m}")


@dataclass(frozen=True)
class OneWayConfig:
    """Ours: narrow corridors become one-way streets (``one_way.py``); off as in the paper.

    Attributes:
        enabled: apply the rule.
        max_width_m: a corridor narrower than this is one-way [m] (two 0.35 m robots
            side by side need 1.4 m; 1.5 m leaves them 0.1 m).
        min_length_m: only runs at least this long are corridors [m] (a doorway is not).
    """

    enabled: bool = False
    max_width_m: float = 1.5
    min_length_m: float = 2.0

    def validate(self) -> None:
        """Raise ValueError on widths or lengths the rule cannot use."""
        for name in ("max_width_m", "min_length_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be finite and > 0, got {value}")


@dataclass(frozen=True)
class GlobalPlannerConfig:
    """The whole global planner.

    Attributes:
        robot_radius_m: radius of the robots' disc [m].
        safety_margin_m: extra clearance added to the radius [m].
        comm_radius_m: communication radius R of the neighbour sets [m]. The
            paper's 1.5 m is shorter than two braking distances at 2 m/s
            (2 x 1.33 m): over ROS two robots met head-on learnt of each other
            0.4 s before contact and passed 0.46 m apart. 8 m equals the local
            planner's ``barrier.radius_m`` (what it could use anyway).
        workers: threads planning robots of a fleet at once (the search releases the GIL).
        start_escape_depth_m: ours: a start whose disc overlaps an obstacle by at
            most this depth [m] (radius plus margin minus its clearance) is joined
            by a straight escape segment, along which the clearance never
            decreases, to the nearest free cell (odometry drift towards a shelf,
            a disc left touching a wall by an evasive move); deeper, or with the
            centre itself on an obstacle, it stays StartOccupied. 0 = no escape.
            0.3 m is most of a 0.35 m robot: only a pose within 5 cm of the
            obstacle's face, a map or localisation error rather than drift, is
            refused. Goals never escape (a goal in collision is an error).
    """

    robot_radius_m: float = 0.35
    safety_margin_m: float = 0.0
    comm_radius_m: float = 8.0
    workers: int = 1
    start_escape_depth_m: float = 0.3
    ags: AgsConfig = field(default_factory=AgsConfig)
    fit: FitConfig = field(default_factory=FitConfig)
    replan: ReplanConfig = field(default_factory=ReplanConfig)
    one_way: OneWayConfig = field(default_factory=OneWayConfig)

    def validate(self) -> None:
        """Raise ValueError on cross-field nonsense."""
        if self.robot_radius_m <= 0:
            raise ValueError(f"robot_radius_m must be > 0, got {self.robot_radius_m}")
        if self.safety_margin_m < 0:
            raise ValueError(f"safety_margin_m must be >= 0, got {self.safety_margin_m}")
        if self.comm_radius_m <= 0:
            raise ValueError(f"comm_radius_m must be > 0, got {self.comm_radius_m}")
        if not 1 <= self.workers <= 64:
            raise ValueError(f"workers must lie in [1, 64], got {self.workers}")
        if not (math.isfinite(self.start_escape_depth_m) and self.start_escape_depth_m >= 0):
            raise ValueError(f"start_escape_depth_m must be finite and >= 0, got {self.start_escape_depth_m}")
        self.ags.validate()
        self.fit.validate()
        self.replan.validate()
        self.one_way.validate()
