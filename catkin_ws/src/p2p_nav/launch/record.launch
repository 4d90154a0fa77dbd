<launch>
  <!-- Record a run with rosbag: the named topics of docs/interfaces.md (never -a), plus
       ground_truth in the sim, into $(arg bag_dir)/<YYYY-MM-DD-HH-MM-SS>_<track>.bag
       (_0.bag, _1.bag, ... every split_duration_s), the parameters beside it in
       <...>_params.yaml. Shutting the launch down (Ctrl-C) closes the bag cleanly.
       Include it from robot.launch / sim.launch (inside the robot's namespace) when
       record:=true; on its own: roslaunch p2p_nav record.launch track:=line1 -->
  <arg name="bag_dir" default="$(env HOME)/.ros/p2p_runs" doc="where the bags go"/>
  <arg name="track" default="run"
       doc="name of the run's track (a waypoint file path is fine: its base name is used)"/>
  <arg name="sim" default="false" doc="true: also record ground_truth"/>
  <arg name="split_duration_s" default="300" doc="start a new bag file every ... s; 0 = one file"/>
  <arg name="extra_topics" default="" doc="more topics to record, space separated"/>
  <arg name="params_ns" default="" doc="parameter namespace saved beside the bag; '' = this one"/>
  <arg name="teach" default="false" doc="true: at the end, print the make_track command that turns the bag into a track"/>

  <node pkg="p2p_nav" type="record_run" name="record_run" output="screen">
    <param name="bag_dir" type="str" value="$(arg bag_dir)"/>
    <param name="track" type="str" value="$(arg track)"/>
    <param name="sim" type="bool" value="$(arg sim)"/>
    <param name="split_duration_s" type="double" value="$(arg split_duration_s)"/>
    <param name="extra_topics" type="str" value="$(arg extra_topics)"/>
    <param name="params_ns" type="str" value="$(arg params_ns)"/>
    <param name="teach" type="bool" value="$(arg teach)"/>
  </node>
</launch>
