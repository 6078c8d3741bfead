<?xml version="1.0"?>
<!-- Bad input: joint elbow has lower limit 1.5 above upper limit -1.5. -->
<robot name="bad_limits">
  <link name="base"/>
  <link name="arm"/>
  <joint name="elbow" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/><limit lower="1.5" upper="-1.5" effort="1" velocity="1"/></joint>
</robot>
