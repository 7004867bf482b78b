<launch>
  <!-- One robot in its namespace <id>/, every name relative (msg/TOPICS.md): the local planner,
       the CAN base driver, its move_base action server, and with sim:=true a fake base on the
       loopback CAN bus (the fleet's can_bus node). On a robot's own computer:
         roslaunch ommp_ros1 robot.launch id:=r0 x:=4.6 y:=0.9 yaw:=0 model:=scout_mini
       with ROS_MASTER_URI pointing at the host that runs the global planner. -->
  <arg name="id" doc="robot id from the robots file: the namespace and the frame prefix"/>
  <arg name="x" default="0.0" doc="start pose in map [m]: the static map -> id/odom"/>
  <arg name="y" default="0.0"/>
  <arg name="yaw" default="0.0" doc="[rad]"/>
  <arg name="sim" default="false" doc="true: a fake base on the loopback bus instead of a real one"/>
  <arg name="fake_base" default="$(arg sim)" doc="start this robot's fake base (false: the fleet's fake_fleet serves it)"/>
  <arg name="robot_radius" default="0.35" doc="disc radius [m] (the robots file's)"/>
  <arg name="model" default="scout_mini" doc="a key of config/base_models.yaml (scout_mini, tracer, ...)"/>
  <!-- the bus on a real robot -->
  <arg name="can_interface" default="socketcan" doc="python-can interface"/>
  <arg name="can_channel" default="can0"/>
  <arg name="can_bitrate" default="500000"/>
  <!-- the loopback bus in simulation (socketcand protocol on 127.0.0.1) -->
  <arg name="can_port" default="29536"/>
  <arg name="sim_channel" default="$(arg id)" doc="the robot's channel on the loopback bus"/>
  <arg name="bus_timeout" default="10" doc="how long the driver waits for its bus [s]"/>
  <arg name="local_planner_config" default="$(find ommp_ros1)/config/local_planner.yaml"/>
  <arg name="driver_config" default="$(find ommp_ros1)/config/driver.yaml"/>
  <arg name="fake_base_config" default="$(find ommp_ros1)/config/fake_base.yaml"/>
  <arg name="move_base" default="true" doc="serve move_base_msgs/MoveBaseAction on move_base"/>
  <arg name="local_planner" default="true" doc="false: drive wheel_cmd yourself (tests, teleoperation)"/>
  <arg name="output" default="log" doc="screen or log"/>
  <arg name="planner_prefix" default="" doc="launch-prefix of the local planner (fleet simulations: nice_group 10, i.e. nice -n 10 with its scheduler group)"/>

  <group ns="$(arg id)">
    <node if="$(arg local_planner)" pkg="ommp_ros1" type="local_planner" name="local_planner"
          output="$(arg output)" launch-prefix="$(arg planner_prefix)">
      <rosparam command="load" file="$(arg local_planner_config)" ns="local_planner"/>
      <param name="local_planner/model/robot_radius_m" value="$(arg robot_radius)"/>
      <rosparam param="initial_pose" subst_value="true">[$(arg x), $(arg y), $(arg yaw)]</rosparam>
    </node>

    <node pkg="ommp_ros1" type="base_driver" name="base_driver" output="$(arg output)">
      <rosparam command="load" file="$(arg driver_config)" ns="driver"/>
      <param name="driver/model" value="$(arg model)"/>
      <!-- On the loopback bus a loaded machine delays feedback frames unevenly, and integrating
           0x221 speeds over their arrival gaps drifted 0.3-3 m in 20 s; the fake base's cumulative
           0x311 wheel distances are exact whatever the delay. Real bases keep driver.yaml's source. -->
      <param if="$(arg sim)" name="driver/odometry_source" value="odometer"/>
      <rosparam param="initial_pose" subst_value="true">[$(arg x), $(arg y), $(arg yaw)]</rosparam>
      <param name="frame_prefix" value="$(arg id)"/>
      <param name="bus_timeout" value="$(arg bus_timeout)"/>
      <rosparam if="$(arg sim)" param="bus" subst_value="true">
        {interface: socketcand, host: 127.0.0.1, port: $(arg can_port), channel: $(arg sim_channel)}
      </rosparam>
      <rosparam unless="$(arg sim)" param="bus" subst_value="true">
        {interface: $(arg can_interface), channel: $(arg can_channel), bitrate: $(arg can_bitrate)}
      </rosparam>
    </node>

    <node if="$(arg fake_base)" pkg="ommp_ros1" type="fake_base" name="fake_base" output="$(arg output)">
      <rosparam command="load" file="$(arg fake_base_config)" ns="fake_base"/>
      <param name="fake_base/model" value="$(arg model)"/>
      <rosparam param="initial_pose" subst_value="true">[$(arg x), $(arg y), $(arg yaw)]</rosparam>
      <param name="bus_timeout" value="$(arg bus_timeout)"/>
      <rosparam param="bus" subst_value="true">
        {interface: socketcand, host: 127.0.0.1, port: $(arg can_port), channel: $(arg sim_channel)}
      </rosparam>
    </node>

    <node if="$(arg move_base)" pkg="ommp_ros1" type="move_base_server" name="move_base_server"
          output="$(arg output)"/>
  </group>
</launch>
