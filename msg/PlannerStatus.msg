# The global planner's outcome for one robot's latest planning request.
uint8 OK=0
uint8 START_OCCUPIED=1
uint8 GOAL_OCCUPIED=2
uint8 OUTSIDE_MAP=3
uint8 NO_PATH=4
uint8 FIT_FAILED=5
uint8 REPLAN_REJECTED=6   # the new path was not faster; the old one is kept

std_msgs/Header header
string robot_id
uint8 code                      # one of the constants above
string message                  # what failed, naming the robot and the cell
