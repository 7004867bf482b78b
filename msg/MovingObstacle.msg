# Something moving that is not part of the fleet (a person, a forklift, another
# vendor's robot), with its predicted trajectory. Always treated as higher
# priority than every robot.
string id                       # unique name of the obstacle
float64 radius                  # radius of its disc [m]
ommp_ros1/TrajectoryPoint[] points   # predicted positions, t relative to the array's header.stamp [s]
