# Wheel speed command for a differential-drive base, sent by the local planner at
# 200 Hz and turned into CAN motion frames by the base driver. A custom message
# because geometry_msgs/Twist carries body rates, while the paper's model and the
# planner's limits are per wheel.
std_msgs/Header header   # stamp: when the command was computed
float64 v_right          # right wheel ground speed [m/s], forward positive
float64 v_left           # left wheel ground speed [m/s], forward positive
