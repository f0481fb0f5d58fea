<?xml version="1.0"?>
<!-- dualkin test robot: URDF `<mimic>` tags on a revolute and on a prismatic joint.
     Without mimic=True Pinocchio ignores the tags and builds independent joints;
     with buildModelFromUrdf(path, mimic=True) it builds JointModelMimic joints that
     share the q/v entries of the joint they mimic:
       q[finger_mimic] = multiplier * q[finger] + offset, and likewise for the slider.
     Primitive geometry only. -->
<robot name="mimic">
  <link name="base">
    <inertial>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
    <visual>
      <geometry><box size="0.2 0.1 0.05"/></geometry>
    </visual>
    <collision>
      <geometry><box size="0.2 0.1 0.05"/></geometry>
    </collision>
  </link>

  <link name="palm">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.1 0.06 0.1"/></geometry>
    </visual>
  </link>
  <joint name="wrist" type="revolute">
    <parent link="base"/>
    <child link="palm"/>
    <origin xyz="0.0 0.0 0.025" rpy="0.1 -0.2 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="2"/>
  </joint>

  <link name="finger">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.00002"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><box size="0.015 0.015 0.08"/></geometry>
    </visual>
  </link>
  <joint name="finger" type="revolute">
    <parent link="palm"/>
    <child link="finger"/>
    <origin xyz="0.04 0.0 0.1" rpy="0.2 0.1 -0.1"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="1.2" effort="2" velocity="2"/>
  </joint>

  <link name="finger_mimic">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.00002"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><box size="0.015 0.015 0.08"/></geometry>
    </visual>
  </link>
  <joint name="finger_mimic" type="revolute">
    <parent link="palm"/>
    <child link="finger_mimic"/>
    <origin xyz="-0.04 0.0 0.1" rpy="-0.2 0.1 3.0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="2.5" effort="2" velocity="4"/>
    <mimic joint="finger" multiplier="-1.5" offset="0.2"/>
  </joint>

  <link name="slider">
    <inertial>
      <mass value="0.05"/>
      <inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.00001" iyz="0" izz="0.00001"/>
    </inertial>
    <visual>
      <geometry><box size="0.02 0.02 0.02"/></geometry>
    </visual>
  </link>
  <joint name="slider" type="prismatic">
    <parent link="palm"/>
    <child link="slider"/>
    <origin xyz="0.0 0.03 0.08" rpy="0.3 0.0 0.2"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.0" upper="0.04" effort="20" velocity="0.2"/>
  </joint>

  <link name="slider_mimic">
    <inertial>
      <mass value="0.05"/>
      <inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.00001" iyz="0" izz="0.00001"/>
    </inertial>
    <visual>
      <geometry><box size="0.02 0.02 0.02"/></geometry>
    </visual>
  </link>
  <joint name="slider_mimic" type="prismatic">
    <parent link="palm"/>
    <child link="slider_mimic"/>
    <origin xyz="0.0 -0.03 0.08" rpy="-0.3 0.1 0.0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.08" upper="0.0" effort="20" velocity="0.4"/>
    <mimic joint="slider" multiplier="-2.0" offset="0.01"/>
  </joint>

  <link name="tip">
    <visual>
      <geometry><sphere radius="0.01"/></geometry>
    </visual>
  </link>
  <joint name="tip_fixed" type="fixed">
    <parent link="finger"/>
    <child link="tip"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
  </joint>
</robot>
