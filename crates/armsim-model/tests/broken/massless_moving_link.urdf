<robot name="r">
  <link name="base"/>
  <link name="arm"/>
  <joint name="j" type="continuous"><parent link="base"/><child link="arm"/></joint>
</robot>
