<robot name="r">
 <link name="a"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
 <link name="b"><collision><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><cylinder radius="0.02" length="0.1"/></geometry></collision></link>
 <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="1" upper="-1" effort="1" velocity="1"/></joint>
</robot>
