<?xml version="1.0"?>
<!-- dualkin test robot: a chain of URDF `prismatic` joints along x, y, z and an
     unaligned axis (PX, PY, PZ, PrismaticUnaligned), with a revolute joint between
     the translations so that the translation axes are not all parallel to the base
     axes. Primitive geometry only. -->
<robot name="prismatic_chain">
  <link name="base">
    <inertial>
      <mass value="2.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
    <visual>
      <geometry><box size="0.2 0.2 0.05"/></geometry>
    </visual>
    <collision>
      <geometry><box size="0.2 0.2 0.05"/></geometry>
    </collision>
  </link>

  <link name="carriage_x">
    <inertial>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <geometry><box size="0.08 0.06 0.04"/></geometry>
    </visual>
  </link>
  <joint name="p_x" type="prismatic">
    <parent link="base"/>
    <child link="carriage_x"/>
    <origin xyz="0.0 0.0 0.05" rpy="0.1 0.2 0.3"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.3" upper="0.3" effort="100" velocity="1"/>
  </joint>

  <link name="carriage_y">
    <inertial>
      <mass value="0.4"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <geometry><box size="0.06 0.08 0.04"/></geometry>
    </visual>
  </link>
  <joint name="p_y" type="prismatic">
    <parent link="carriage_x"/>
    <child link="carriage_y"/>
    <origin xyz="0.02 0.0 0.04" rpy="-0.2 0.1 0.5"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.2" upper="0.25" effort="100" velocity="1"/>
  </joint>

  <link name="column">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0002"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.2"/></geometry>
    </visual>
  </link>
  <joint name="p_z" type="prismatic">
    <parent link="carriage_y"/>
    <child link="column"/>
    <origin xyz="0.0 0.01 0.04" rpy="0.3 0.0 -0.4"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.4" effort="100" velocity="1"/>
  </joint>

  <link name="turret">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0003"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.04"/></geometry>
    </visual>
  </link>
  <joint name="turn" type="revolute">
    <parent link="column"/>
    <child link="turret"/>
    <origin xyz="0.0 0.0 0.2" rpy="0.5 -0.3 0.2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="10" velocity="2"/>
  </joint>

  <link name="rod">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.00002"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.1"/></geometry>
    </visual>
  </link>
  <joint name="p_unaligned" type="prismatic">
    <parent link="turret"/>
    <child link="rod"/>
    <origin xyz="0.02 -0.01 0.04" rpy="-0.6 0.4 0.8"/>
    <axis xyz="0.36 0.48 0.8"/>
    <limit lower="-0.1" upper="0.2" effort="50" velocity="0.5"/>
  </joint>

  <link name="tip">
    <visual>
      <geometry><sphere radius="0.012"/></geometry>
    </visual>
  </link>
  <joint name="tip_fixed" type="fixed">
    <parent link="rod"/>
    <child link="tip"/>
    <origin xyz="0 0 0.1" rpy="0.3 0 0"/>
  </joint>
</robot>
