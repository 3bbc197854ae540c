<?xml version="1.0"?>
<!-- Every way a URDF joint can point, on a tree with two arms (tips tip_a and tip_b): signed
     coordinate axes, axes in a coordinate plane, a general unit axis, an unnormalised integer
     axis, an omitted axis (x) and origin, continuous and prismatic joints, fixed joints folded
     between moving ones, and a branch that is not a chain's own (side). -->
<robot name="odd_axes">
  <link name="base"/>
  <link name="l1"/><link name="l1a"/><link name="l2"/><link name="l3"/><link name="l4"/>
  <link name="tip_a"/>
  <link name="l5"/><link name="l6"/><link name="l7"/><link name="l8"/><link name="tip_b"/>
  <joint name="j1" type="continuous">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0.1 -0.05 0.3" rpy="0 0 0.4"/>
    <axis xyz="0 0 -1"/>
  </joint>
  <joint name="f1" type="fixed">
    <parent link="l1"/><child link="l1a"/>
    <origin xyz="0 0.02 0.1" rpy="0 0 1.5707963267948966"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="l1a"/><child link="l2"/>
    <origin xyz="0.25 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0.6 0 0.8"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="j3" type="prismatic">
    <parent link="l2"/><child link="l3"/>
    <origin xyz="0 0.1 0.2" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.2" upper="0.4" effort="1" velocity="1"/>
  </joint>
  <joint name="j4" type="revolute">
    <parent link="l3"/><child link="l4"/>
    <origin xyz="0.05 0.05 0.05"/>
    <axis xyz="0.48 0.6 0.64"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="tool_a" type="fixed">
    <parent link="l4"/><child link="tip_a"/>
    <origin xyz="0 0 0.12"/>
  </joint>
  <joint name="j5" type="revolute">
    <parent link="l1"/><child link="l5"/>
    <origin xyz="0 0 0.15" rpy="0 0.7853981633974483 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="j6" type="prismatic">
    <parent link="l5"/><child link="l6"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0.8 -0.6"/>
    <limit lower="0" upper="0.3" effort="1" velocity="1"/>
  </joint>
  <joint name="j7" type="continuous">
    <parent link="l6"/><child link="l7"/>
    <origin xyz="0 0 0.1" rpy="3.141592653589793 0 0"/>
    <axis xyz="1 -1 0"/>
  </joint>
  <joint name="j8" type="revolute">
    <parent link="l7"/><child link="l8"/>
    <origin xyz="0.02 0 0.08" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5" upper="1.5" effort="1" velocity="1"/>
  </joint>
  <joint name="tool_b" type="fixed">
    <parent link="l8"/><child link="tip_b"/>
    <origin xyz="0.01 0 0.12" rpy="0.3 -0.2 0.5"/>
  </joint>
</robot>
