<?xml version="1.0"?>
<!-- Only the message files reel's dVRK backend uses, vendored for its code generation. -->
<package format="2">
  <name>std_msgs</name>
  <version>0.0.0</version>
  <description>Vendored subset of the ROS std_msgs message package.</description>
  <maintainer email="reel@example.invalid">reel</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
</package>
