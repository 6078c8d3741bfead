<?xml version="1.0"?>
<!-- Bad input: link arm's collision mesh is in package no_such_pkg, which is in none of the
     searched directories (GRASP_PACKAGE_PATH, ROS_PACKAGE_PATH, this directory and above). -->
<robot name="missing_package">
  <link name="base"/>
  <link name="arm">
    <collision><geometry><mesh filename="package://no_such_pkg/meshes/arm.stl"/></geometry></collision>
  </link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
