<?xml version="1.0"?>
<!-- Bad input: joint j1 names parent link "upper_arm", which is not declared. -->
<robot name="missing_parent">
  <link name="base"/>
  <link name="forearm"/>
  <joint name="j1" type="revolute"><parent link="upper_arm"/><child link="forearm"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
