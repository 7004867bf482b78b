# Global planner (paper Section III.C-III.E); defaults = the paper's values where it
# gives them. Load with ommp_ros1.config.from_dict(GlobalPlannerConfig, ...).
robot_radius_m: 0.35      # disc radius of every robot [m]
safety_margin_m: 0.0      # extra clearance on top of the radius [m]
comm_radius_m: 8.0        # communication radius R of the neighbour sets [m]; the paper's 1.5 m < two braking distances
workers: 1                # threads planning a fleet at once (the A* releases the GIL)
start_escape_depth_m: 0.3 # ours: a start disc overlapping an obstacle this deep [m] escapes along non-decreasing clearance (0 = never)
ags:
  order: 4                # AGS order N (the paper's figure shows 4)
  penalty_radius_m: 0.2   # virtual obstacle disc around each lower-order turning point [m]
  penalty_cost: 5.0       # cost multiplier of those discs where hard walls would cut the way
  max_detour: 0.05        # a higher order may be at most 5 % longer than order 1
  heuristic_weight: 1.0   # 1 = optimal A*; 1.2 is 15-40 % faster (paths +0.2 %) but weakens the order-N clearance gain
  window_margin_m: 3.0    # search window around start/goal (order 1) or order 1's path [m]
  coarsen: 2              # search on 2 x 2 blocks (1 = every cell); fit and check on every cell
fit:
  degree: 3               # clamped NURBS degree
  max_rounds: 12          # midpoint-insertion rounds before FitError
  sample_spacing_m: 0.05  # largest spacing of the returned path [m]
  key_tolerance_cells: 1.0 # first fit points: Douglas-Peucker vertices of the AGS path (0 = all turns)
  check_step_cells: 0.5   # first collision-check sampling step [cells] (gaps kept <= 0.9 cell)
replan:
  mode: penalty           # penalty (heuristic value 10000) or closed (CloseList)
  region_cost: 10000.0    # the paper's value
  region_radius_m: 0.7    # disc around each point another robot will occupy [m]
  lookahead_m: 4.5        # ours: S_pred, path ahead a 1.5 s local plan aims at (3 m reach + 1.5 m forward search)
  t_opti_cap_s: 600.0     # ours: T_opti of a local plan that makes no progress [s]
  trajectory_timeout_s: 1.0 # ours: an older local trajectory no longer gives the pace [s]
  pace_window_s: 3.0      # ours: else the pace is the progress over this much state history [s]
  blocked_after_s: 3.0    # ours: STOPPED/FAILED this long -> closed region in the others' replans [s]
  blocker_margin_m: 0.05  # ours: closed disc of a blocked robot = 2 robot radii + this [m]
one_way:                  # ours, off as in the paper: narrow corridors become one-way streets
  enabled: false
  max_width_m: 1.5        # corridors narrower than this (two 0.35 m robots need 1.4 m to pass) [m]
  min_length_m: 2.0       # only runs at least this long are corridors [m]
