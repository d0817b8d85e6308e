<robot name="r">
  <link name="base"/>
  <link name="arm"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="stray"/>
  <joint name="j" type="continuous"><parent link="base"/><child link="arm"/></joint>
</robot>
