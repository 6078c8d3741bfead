<?xml version="1.0"?>
<!-- Bad input: link arm's collision mesh meshes/no_such_arm.stl does not exist. -->
<robot name="missing_mesh">
  <link name="base"/>
  <link name="arm">
    <collision><geometry><mesh filename="meshes/no_such_arm.stl"/></geometry></collision>
  </link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
