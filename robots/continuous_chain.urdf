<?xml version="1.0"?>
<!-- dualkin test robot: a chain of URDF `continuous` (unbounded revolute) joints about
     x, y, z and two unaligned axes. Pinocchio builds RUBX / RUBY / RUBZ and
     RevoluteUnboundedUnaligned joints, each with nq = 2 (cos, sin) and nv = 1.
     Primitive geometry only. -->
<robot name="continuous_chain">
  <link name="base">
    <inertial>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
    <visual>
      <geometry><cylinder radius="0.08" length="0.05"/></geometry>
    </visual>
    <collision>
      <geometry><cylinder radius="0.08" length="0.05"/></geometry>
    </collision>
  </link>

  <link name="l1">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0004"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.2"/></geometry>
    </visual>
  </link>
  <joint name="c_unaligned_1" type="continuous">
    <parent link="base"/>
    <child link="l1"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0.3 0.5 0.81"/>
  </joint>

  <link name="l2">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0015" ixy="0" ixz="0" iyy="0.0015" iyz="0" izz="0.0003"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.2"/></geometry>
    </visual>
  </link>
  <joint name="c_x" type="continuous">
    <parent link="l1"/>
    <child link="l2"/>
    <origin xyz="0.02 0.01 0.2" rpy="0.3 -0.1 0.7"/>
    <axis xyz="1 0 0"/>
  </joint>

  <link name="l3">
    <inertial>
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0002"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.16"/></geometry>
    </visual>
  </link>
  <joint name="c_y" type="continuous">
    <parent link="l2"/>
    <child link="l3"/>
    <origin xyz="-0.01 0.03 0.2" rpy="-0.4 0.5 0.2"/>
    <axis xyz="0 1 0"/>
  </joint>

  <link name="l4">
    <inertial>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015" length="0.12"/></geometry>
    </visual>
  </link>
  <joint name="c_z" type="continuous">
    <parent link="l3"/>
    <child link="l4"/>
    <origin xyz="0.0 0.0 0.16" rpy="0.2 0.3 -0.6"/>
    <axis xyz="0 0 1"/>
  </joint>

  <link name="l5">
    <inertial>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/>
    </inertial>
    <visual>
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.012" length="0.08"/></geometry>
    </visual>
  </link>
  <joint name="c_unaligned_2" type="continuous">
    <parent link="l4"/>
    <child link="l5"/>
    <origin xyz="0.01 -0.02 0.12" rpy="-0.7 0.1 0.9"/>
    <axis xyz="-0.48 0.6 0.64"/>
  </joint>

  <link name="tip">
    <visual>
      <geometry><sphere radius="0.015"/></geometry>
    </visual>
  </link>
  <joint name="tip_fixed" type="fixed">
    <parent link="l5"/>
    <child link="tip"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
  </joint>
</robot>
