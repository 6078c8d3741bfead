<robot name="r">
 <link name="a"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
 <link name="b"><collision><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><mesh filename="prism.obj"/></geometry></collision></link>
 <joint name="j" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint>
</robot>
