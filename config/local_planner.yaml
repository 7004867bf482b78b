# Local planner parameters (ommp_ros1.local_planner.config.LocalPlannerConfig).
# Defaults are the paper's Tables 1-2 where it gives values; units in the field names
# and in the dataclass docs. Unknown keys are rejected.
model:
  axle_track_m: 0.45
  wheel_radius_m: 0.0875
  robot_radius_m: 0.3
limits:
  wheel_speed_mps: 2.0
  wheel_accel_mps2: 1.5
  allow_reverse: true
horizon:
  matching_points: 15
  step_s: 0.1
  solve_hz: 20.0
  control_hz: 200.0
  solve_time_limit_s: 0.2
  forward_search_m: 1.5
weights:
  time: 1.0
  terminal: 20.0
  path: 100.0
  path_yield: 0.2
  effort: 0.05
  stop: 20.0
barrier:
  margin_m: 0.05
  gamma: 0.5
  hard_radius_m: 5.0
  radius_m: 8.0
  hard_within_reach: false  # beyond the paper, opt-in: also hard beyond R_l when it can meet this robot inside the horizon
  terminal_stop: true  # beyond the paper: a plan ends where it can still brake short of d0 behind each hard obstacle
  braking_room_steps: 0  # beyond the paper, opt-in: from the first N matching points, braking stops d0 short of where a robot ahead or braking would stop (0 = off)
  c0: 20.0
  c1: 1.0
  c2: 1.0
  soft_extra_m: 0.5
  priority_hysteresis_m: 1.0
  off_plan_outranks: true  # beyond the paper (fleet safety): false restores the paper's rule
  guard_radius_m: 3.5  # beyond the paper: keep clear of lower neighbours' braking this close [m] (0 = off)
  guard_higher: false  # beyond the paper, opt-in: also of where a higher robot this one follows would stop
  relaxed_d0_factors: [0.5, 0.0]  # beyond the paper: a failed solve is retried with d0 scaled by these ([] = off)
  hold_braking: true  # beyond the paper: a braking robot waits for braking higher neighbours to leave braking first
  followers_brake: true  # beyond the paper: a robot whose solve failed brakes even if a robot following it must brake too
  off_plan_hold_s: 1.5  # beyond the paper: a neighbour seen off a solved plan outranks everyone this long [s]
  max_obstacles: 10
  slot_buckets:
  - 0
  - 2
  - 5
  - 10
static:
  sectors: 6
  search_radius_m: 1.5
  margin_m: 0.02
lanes:  # beyond the paper, opt-in: track a line right of the global path, so robots met head-on pass
  offset_m: 0.0  # shift to the path's right [m] (0 = the paper: track the path; 0.4 lets 0.35 m robots pass)
  wall_gap_m: 0.1  # the shifted line keeps this much more than the static clearance [m]
  slope: 0.5  # the shift changes by at most this much per metre of path
  smooth_m: 0.5  # ... and is smoothed over this far either side [m]
  levels: 8  # shifts tried between 0 and offset_m
solver:
  name: fatrop
  fallback: ipopt
  jit: true
  cache_dir: ''
  max_iter: 100
  tolerance: 1.0e-05
trigger:
  stall_time_s: 3.0
  progress_min_m: 0.2
overload:  # beyond the paper: a robot whose solves stall drives slower for a while
  speed_mps: 0.5  # wheel speeds are capped at this [m/s] (0 = off) ...
  stall_s: 0.1  # ... after a solve that took longer than this [s] ...
  hold_s: 2.0  # ... for this long [s]
  blind_s: 1.5  # a plan overdue this long is braked on its path (the rest was planned blind) [s]
