cmake_minimum_required(VERSION 3.0.2)
project(ommp_ros1)

find_package(catkin REQUIRED COMPONENTS
  message_generation
  std_msgs
  geometry_msgs
  nav_msgs
)

catkin_python_setup()

add_message_files(FILES
  LocalTrajectory.msg
  MovingObstacle.msg
  MovingObstacleArray.msg
  NeighbourSet.msg
  PlannerStatus.msg
  ReplanRequest.msg
  RobotState.msg
  TrajectoryPoint.msg
  WeightedPath.msg
  WheelCommand.msg
)

generate_messages(DEPENDENCIES std_msgs geometry_msgs nav_msgs)

catkin_package(CATKIN_DEPENDS message_runtime std_msgs geometry_msgs nav_msgs)

catkin_install_python(PROGRAMS
  nodes/map_node
  nodes/fleet_viz
  nodes/fleet_spawner
  nodes/move_base_server
  nodes/base_driver
  nodes/fake_base
  nodes/fake_fleet
  nodes/can_bus
  nodes/global_planner
  nodes/local_planner
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION}
)

install(DIRECTORY launch maps config
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}
)
install(FILES drivers/agilex_v2.dbc
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/drivers
)
# CAN bring-up scripts: `rosrun ommp_ros1 bringup_can0.sh` on an installed robot.
install(PROGRAMS drivers/bringup_can0.sh drivers/bringup_vcan0.sh nodes/nice_group
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION}
)

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  file(GLOB OMMP_ROSTESTS RELATIVE ${PROJECT_SOURCE_DIR} test/rostest/*.test)
  foreach(test_file ${OMMP_ROSTESTS})
    add_rostest(${test_file})
  endforeach()
endif()
