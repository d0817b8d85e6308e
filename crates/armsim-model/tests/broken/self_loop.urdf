<robot name="r">
  <link name="base"/>
  <joint name="j0" type="fixed"><parent link="base"/><child link="base"/></joint>
</robot>
