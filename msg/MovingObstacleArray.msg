# All moving obstacles known at header.stamp (frame_id: map).
std_msgs/Header header
ommp_ros1/MovingObstacle[] obstacles
