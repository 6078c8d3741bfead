<robot name="r">
 <link name="a"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
 <link name="b"><collision><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><sphere radius="0.03"/></geometry></collision></link>
 <joint name="j" type="prismatic"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
