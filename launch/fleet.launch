<launch>
  <!-- A whole fleet in this launch's namespace: the map, the global planner, the loopback CAN bus
       when simulated, fleet_viz (and rviz), an optional bag, and one robot.launch per robot of the
       scenario, started by fleet_spawner (roslaunch XML cannot loop over a robots file).
         roslaunch ommp_ros1 fleet.launch scenario:=warehouse robots:=8
         roslaunch ommp_ros1 fleet.launch map:=/path/m.yaml robots_file:=/path/r.yaml
       Two fleets on one master: start each in its own namespace; they may share one loopback bus
       (robot channels are qualified by the namespace), e.g.
         ROS_NAMESPACE=/fleet_a roslaunch ommp_ros1 fleet.launch
         ROS_NAMESPACE=/fleet_b roslaunch ommp_ros1 fleet.launch can_bus:=false -->
  <arg name="scenario" default="warehouse" doc="a shipped scenario (ignored when map and robots_file are set)"/>
  <arg name="robots" default="0" doc="use the first N robots (0 = all)"/>
  <arg name="map" default="" doc="map_server YAML (with robots_file)"/>
  <arg name="robots_file" default="" doc="robots YAML (with map)"/>
  <arg name="sim" default="true" doc="fake bases on a loopback CAN bus (false: real bases, see README)"/>
  <arg name="spawn_robots" default="true" doc="false on a lab host: the robots run robot.launch themselves"/>
  <arg name="model" default="scout_mini" doc="base model of every robot (config/base_models.yaml)"/>
  <arg name="can_port" default="29536" doc="TCP port of the loopback bus on 127.0.0.1"/>
  <arg name="can_bus" default="true" doc="start the loopback bus (false: share another fleet's on can_port)"/>
  <arg name="local_planner" default="true" doc="false: robots without local planners (wiring tests)"/>
  <arg name="local_planner_config" default="$(find ommp_ros1)/config/local_planner.yaml"/>
  <arg name="rviz" default="false"/>
  <arg name="viz" default="true" doc="publish fleet_markers"/>
  <arg name="record" default="" doc="bag file to record the fleet's topics to ('' = none)"/>
  <arg name="startup_timeout" default="60" doc="a robot not publishing its state by then is reported [s]"/>
  <arg name="output" default="log"/>
  <arg name="use_scenario" value="$(eval map == '' or robots_file == '')"/>

  <node pkg="ommp_ros1" type="map_node" name="map_node" required="true" output="$(arg output)">
    <param name="scenario" value="$(arg scenario)"/>
    <param name="map" value="$(arg map)"/>
  </node>

  <!-- The fleet's robots, started by the spawner together with the global planner (given exactly
       these robots), the loopback CAN bus when simulated (stopped after the drivers) and the bag. -->
  <node pkg="ommp_ros1" type="fleet_spawner" name="fleet_spawner" required="true" output="screen">
    <param if="$(arg use_scenario)" name="scenario" value="$(arg scenario)"/>
    <param unless="$(arg use_scenario)" name="map" value="$(arg map)"/>
    <param unless="$(arg use_scenario)" name="robots_file" value="$(arg robots_file)"/>
    <param name="robots_count" value="$(arg robots)"/>
    <param name="startup_timeout_s" value="$(arg startup_timeout)"/>
    <param name="record" value="$(arg record)"/>
    <param name="spawn_robots" value="$(arg spawn_robots)"/>
    <param if="$(eval sim and can_bus)" name="can_port" value="$(arg can_port)"/>
    <rosparam param="robot_args" subst_value="true">
      {sim: $(arg sim), model: $(arg model), can_port: $(arg can_port), output: $(arg output),
       local_planner: $(arg local_planner), local_planner_config: $(arg local_planner_config)}
    </rosparam>
  </node>

  <node if="$(arg viz)" pkg="ommp_ros1" type="fleet_viz" name="fleet_viz" output="$(arg output)">
    <param if="$(arg use_scenario)" name="scenario" value="$(arg scenario)"/>
    <param unless="$(arg use_scenario)" name="robots_file" value="$(arg robots_file)"/>
    <param name="robots_count" value="$(arg robots)"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find ommp_ros1)/config/ommp.rviz"/>
</launch>
