# A robot's global path with the per-point weights the priority scheme uses. The
# plain geometry is also published as nav_msgs/Path (for rviz and other tools);
# this message adds what nav_msgs/Path cannot carry.
std_msgs/Header header          # frame_id: map
string robot_id
uint32 revision                 # increases with every new path for this robot
bool replanned                  # true when produced by a replan request
nav_msgs/Path path              # the fitted curve, sampled at <= 0.05 m
float64[] weight                # remaining path length at each pose [m]
float64[] curvature             # signed curvature at each pose [1/m]
