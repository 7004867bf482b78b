# What a robot's local planner reports about itself at >= 10 Hz (to the global
# planner, the neighbours and rviz). nav_msgs/Odometry lacks the weight, the
# replan flag and the planner's status, hence this message.
uint8 IDLE=0        # no path yet
uint8 MOVING=1      # following its path
uint8 WAITING=2     # halted or slowed for a higher-priority robot
uint8 ARRIVED=3     # at its goal
uint8 STOPPED=4     # controlled stop (stale input, failed planner); see message
uint8 FAILED=5      # cannot reach its goal; see message

std_msgs/Header header          # frame_id: map
string robot_id
geometry_msgs/Pose2D pose       # x, y [m], theta [rad] in the map frame
float64 v_right                 # measured right wheel speed [m/s]
float64 v_left                  # measured left wheel speed [m/s]
float64 weight                  # remaining path length [m]: the priority weight
bool replan                     # replan flag raised (Algorithm 2)
uint8 status                    # one of the constants above
string message                  # why, for STOPPED/FAILED/WAITING (empty otherwise)
