# A robot's current local plan, published at every solve (20 Hz) for the robots
# near it, which treat it as an oblique-cylinder space-time obstacle. No standard
# message carries timed states with wheel speeds (nav_msgs/Path has no times).
# It also carries the solve's figures, so a bag shows whether the planner kept its
# period (`report`, `bench ros_fleet`).
uint8 SOLVED=0                  # a fresh solution of the NLP
uint8 FALLBACK=1                # the previous solved plan's rest (the solve failed or was late)
uint8 BRAKING=2                 # a controlled stop (no previous plan, or the fallback would collide)
uint8 EVADING=3                 # a fresh solution of the relaxed NLP (barriers as penalties)
uint8 OVERDUE=4                 # not a solve: while the next solve is overdue, the last plan slowed
                                # (published at 10 Hz until a solve returns; solve figures zero)
std_msgs/Header header          # frame_id: map; stamp: time origin of points[].t (the solve's start)
string robot_id                 # the planning robot
float64 weight                  # its priority weight: remaining path length [m]
float64 radius                  # its disc radius [m]
ommp_ros1/TrajectoryPoint[] points   # the planned states, t ascending [s]
uint8 status                    # SOLVED, FALLBACK, BRAKING or EVADING
string solver                   # the NLP solver that ran last ("fatrop", "ipopt")
string solver_status            # its return status ('' when unknown)
float64 solve_time              # wall time of the NLP solve(s) [s]
float64 cpu_time                # CPU time of the solving thread in them [s]
float64 cycle_time              # from this solve period's scheduled start to publication [s]
uint32 missed_periods           # solve periods since the previous trajectory in which no solve started
float64 period                  # the solve period 1 / solve_hz [s]; cycle_time <= period: on time
