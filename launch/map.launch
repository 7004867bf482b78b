<launch>
  <!-- The map of a scenario (or any map_server YAML), latched on `map`. -->
  <arg name="scenario" default="warehouse" doc="shipped scenario whose map to publish"/>
  <arg name="map" default="" doc="map_server YAML; overrides scenario when set"/>
  <arg name="frame_id" default="map"/>
  <node pkg="ommp_ros1" type="map_node" name="map_node" required="true">
    <param name="scenario" value="$(arg scenario)"/>
    <param name="map" value="$(arg map)"/>
    <param name="frame_id" value="$(arg frame_id)"/>
  </node>
</launch>
