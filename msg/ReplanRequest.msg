# A robot asks the global planner for a new path that avoids the regions the
# robots blocking it will occupy (Algorithm 3). Sent as a topic, not a service,
# so the local planner never blocks on the global planner.
std_msgs/Header header          # frame_id: map
string robot_id
geometry_msgs/Pose2D pose       # where the robot is now [m, rad]
string[] blocking_robots        # the higher-priority robots that block it
geometry_msgs/Point[] avoid     # centres of the regions to avoid [m] (z unused)
float64 avoid_radius            # radius of each region [m]; 0: the global planner's replan.region_radius_m
float64 max_pace                # > 0: it asks because it stalled, having moved along its path slower than
                                # this [m/s] whatever its trajectory shows (T_opti uses no more); 0: none
