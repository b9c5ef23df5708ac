<!-- gvio live on a stereo+IMU rig or on `rosbag play` (docs/ros.md):
       ROS_PACKAGE_PATH=<gvio>/ros roslaunch gvio_ros gvio.launch calibration:=camchain.yaml out:=run1
     Topics and frames are parameters; any configuration key can be set as a private parameter
     with its dots as slashes (<param name="ros/world_frame" value="odom"/>), or in `set`. -->
<launch>
  <arg name="config" default=""/>       <!-- preset YAML; "" = configs/euroc.yaml -->
  <arg name="calibration" default=""/>  <!-- Kalibr camchain; "" = the CameraInfo topics -->
  <arg name="out" default=""/>          <!-- trajectory.txt, report.json, ... on shutdown -->
  <arg name="cam0" default="/cam0/image_raw"/>
  <arg name="cam1" default="/cam1/image_raw"/>
  <arg name="imu" default="/imu0"/>
  <arg name="world_frame" default="world"/>
  <arg name="body_frame" default="imu"/>
  <arg name="set" default="[]"/>        <!-- more overrides: "[frontend.stereo.matcher=klt]" -->
  <node name="gvio" pkg="gvio_ros" type="gvio_node" output="screen" required="true">
    <param name="config" value="$(arg config)"/>
    <param name="calibration" value="$(arg calibration)"/>
    <param name="out" value="$(arg out)"/>
    <param name="dataset/cam0_topic" value="$(arg cam0)"/>
    <param name="dataset/cam1_topic" value="$(arg cam1)"/>
    <param name="dataset/imu_topic" value="$(arg imu)"/>
    <param name="ros/world_frame" value="$(arg world_frame)"/>
    <param name="ros/body_frame" value="$(arg body_frame)"/>
    <rosparam param="set" subst_value="true">$(arg set)</rosparam>
  </node>
</launch>
