<?xml version="1.0"?>
<!-- Makes this folder a ROS 1 package for roslaunch (ROS_PACKAGE_PATH=<gvio>/ros): its node
     is gvio_node, a wrapper that runs `gvio ros`. gvio itself builds with CMake, not catkin. -->
<package format="2">
  <name>gvio_ros</name>
  <version>0.1.0</version>
  <description>gvio stereo visual-inertial odometry, live on ROS 1 topics (docs/ros.md)</description>
  <maintainer email="gvio@example.org">gvio developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>roscpp</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
</package>
