<?xml version="1.0"?>
<!-- dualkin test robot: a URDF `floating` joint base (free flyer) carrying a revolute
     joint about x, a prismatic joint along z and a revolute joint about an unaligned
     axis. Primitive geometry only. -->
<robot name="floating">
  <link name="world"/>
  <link name="body">
    <inertial>
      <origin xyz="0.01 0 0" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.03" ixy="0.001" ixz="0" iyy="0.04" iyz="0" izz="0.05"/>
    </inertial>
    <visual>
      <geometry><box size="0.4 0.3 0.15"/></geometry>
    </visual>
    <collision>
      <geometry><box size="0.4 0.3 0.15"/></geometry>
    </collision>
  </link>
  <joint name="floating_base" type="floating">
    <parent link="world"/>
    <child link="body"/>
    <origin xyz="0.2 0.1 0.5" rpy="0.1 0.2 -0.3"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.2"/></geometry>
    </visual>
  </link>
  <joint name="hip" type="revolute">
    <parent link="body"/>
    <child link="link1"/>
    <origin xyz="0.15 0.05 0.075" rpy="0.2 0.1 0.5"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.57" upper="1.57" effort="10" velocity="4"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0003"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.1"/></geometry>
    </visual>
  </link>
  <joint name="slider" type="prismatic">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.0 -0.01 0.2" rpy="-0.3 0.2 0.1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.05" upper="0.15" effort="50" velocity="0.5"/>
  </joint>

  <link name="link3">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.1"/></geometry>
    </visual>
  </link>
  <joint name="wrist" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.01 0.0 0.1" rpy="0.4 -0.5 0.6"/>
    <axis xyz="0.6 0 0.8"/>
    <limit lower="-3.0" upper="3.0" effort="5" velocity="6"/>
  </joint>

  <link name="tip">
    <visual>
      <geometry><sphere radius="0.02"/></geometry>
    </visual>
  </link>
  <joint name="tip_fixed" type="fixed">
    <parent link="link3"/>
    <child link="tip"/>
    <origin xyz="0.1 0 0" rpy="0 0 0.25"/>
  </joint>
</robot>
