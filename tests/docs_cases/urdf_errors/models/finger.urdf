<?xml version="1.0"?>
<!-- A 4-joint finger for the error messages of docs/hands.md §9 (tests/test_docs.py). -->
<robot name="finger">
  <link name="base"/>
  <link name="l1"/>
  <link name="l2"/>
  <link name="l3"/>
  <link name="tip">
    <collision><geometry><sphere radius="0.01"/></geometry></collision>
    <collision><geometry><box size="0.01 0.01 0.01"/></geometry></collision>
    <collision><geometry><cylinder radius="0.01" length="0.02"/></geometry></collision>
    <collision><geometry><sphere radius="0.005"/></geometry></collision>
    <collision><geometry><mesh filename="pad.stl"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/><origin xyz="0 0 0.01"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/><origin xyz="0 0 0.03"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1.5" effort="1" velocity="1"/>
  </joint>
  <joint name="j3" type="revolute">
    <parent link="l2"/><child link="l3"/><origin xyz="0 0 0.04"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1.5" effort="1" velocity="1"/>
  </joint>
  <joint name="j4" type="revolute">
    <parent link="l3"/><child link="tip"/><origin xyz="0 0 0.03"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1.5" effort="1" velocity="1"/>
  </joint>
</robot>
