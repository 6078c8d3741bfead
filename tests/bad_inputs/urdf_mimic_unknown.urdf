<?xml version="1.0"?>
<!-- Bad input: joint spread2 mimics a joint (finger_spread) that the URDF does not declare. -->
<robot name="mimic_unknown">
  <link name="palm"/>
  <link name="finger1"/>
  <link name="finger2"/>
  <joint name="spread1" type="revolute"><parent link="palm"/><child link="finger1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="spread2" type="revolute"><parent link="palm"/><child link="finger2"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="finger_spread"/></joint>
</robot>
