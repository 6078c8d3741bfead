<?xml version="1.0"?>
<!-- Bad input: two finger joints that mimic each other (a mimic cycle). -->
<robot name="mimic_cycle">
  <link name="palm"/>
  <link name="finger1"/>
  <link name="finger2"/>
  <joint name="spread1" type="revolute"><parent link="palm"/><child link="finger1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="spread2" multiplier="-1"/></joint>
  <joint name="spread2" type="revolute"><parent link="palm"/><child link="finger2"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="spread1" multiplier="-1"/></joint>
</robot>
