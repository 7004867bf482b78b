# Fleet simulator (python -m ommp_ros1 sim); load with
# ommp_ros1.config.from_dict(ommp_ros1.sim.SimConfig, yaml, "sim"). Units in the names.
max_time_s: 120.0            # stop after this much simulated time
sample_period_s: 0.05        # rows of trajectories.csv
comm_radius_m: null          # null: the local planner's barrier.radius_m (8 m); the paper's R = 1.5 m
message_delay_periods: 1     # neighbours' trajectories arrive one planning period late (as over ROS)
priority: remaining          # remaining (the paper) | id (fixed order, for comparison)
replan: true                 # Algorithm 3 (--no-replan switches it off)
replan_cooldown_s: 2.0       # at most one replan request per robot this often
replan_min_remaining_m: 3.0  # no replanning this close to the goal, unless the robot stalled
parked_margin_m: 0.15        # a parked robot is a closed disc of two radii + this in replans
arrival_tolerance_m: 0.15    # arrived: this close to the goal ...
arrival_speed_mps: 0.1       # ... and both wheels slower than this
stall_time_s: 15.0           # no robot got 0.2 m nearer its goal or arrived for this long: deadlock / livelock
progress_min_m: 0.2
progress_cell_m: 0.2         # cell of the geodesic distance field measuring progress
yielding: false              # the yielding rule (beyond the paper; see sim/yielding.py)
yield_after_s: 4.0
make_way: false              # a robot parked at its goal steps aside for robots it shuts in (sim/make_way.py)
make_way_after_s: 4.0        # a robot without progress this long is checked for parked robots shutting it in
make_way_detour_m: 5.0       # ... they do if the way round them is this much longer, or there is none
make_way_max_s: 60.0         # a robot away from its goal goes back after this long in any case
limit_tolerance: 1.0e-6
solve_budget: iterations     # iterations: repeatable (no wall-clock judgement of solves) | wall: as the node
workers: 0                   # processes solving the local planners: 0 = one per core (>= 4 robots each), 1 = this one
