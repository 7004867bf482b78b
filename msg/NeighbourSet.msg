# The robots within the communication radius R of one robot, from the global
# planner's distance table, published at >= 10 Hz.
std_msgs/Header header
string robot_id                 # the robot this set is for
float64 radius                  # the communication radius R used [m]
string[] neighbours             # ids of the robots within R, nearest first
float64[] distance              # their distances [m], same order
