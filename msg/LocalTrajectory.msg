# A robot's current local plan, published at every solve (20 Hz) for the robots
# near it, which treat it as an oblique-cylinder space-time obstacle. No standard
# message carries timed states with wheel speeds (nav_msgs/Path has no times).
std_msgs/Header header          # frame_id: map; stamp: time origin of points[].t
string robot_id                 # the planning robot
float64 weight                  # its priority weight: remaining path length [m]
float64 radius                  # its disc radius [m]
ommp_ros1/TrajectoryPoint[] points   # the planned states, t ascending [s]
