<?xml version="1.0"?>
<!-- Bad input: link arm's collision mesh is COLLADA (.dae), a format grasp-robot does not
     read (refused by its format before the file is looked for). A visual .dae is fine. -->
<robot name="dae_mesh">
  <link name="base"/>
  <link name="arm">
    <visual><geometry><mesh filename="meshes/arm_visual.dae"/></geometry></visual>
    <collision><geometry><mesh filename="meshes/arm.dae"/></geometry></collision>
  </link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
