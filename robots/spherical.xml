<!-- dualkin test robot (MJCF): a `ball` joint (Pinocchio JointModelSpherical,
     quaternion q block) followed by a hinge about an unaligned axis, a slide along x,
     and one body carrying two joints (a hinge and a slide), which Pinocchio's MJCF
     parser merges into a single JointModelComposite. Primitive geometry only. -->
<mujoco model="spherical">
  <compiler angle="radian"/>
  <worldbody>
    <body name="base">
      <geom name="base_geom" type="box" size="0.1 0.1 0.05" mass="2"/>
      <body name="ball_link" pos="0.02 -0.01 0.05" euler="0.1 0.2 0.3">
        <joint name="ball" type="ball"/>
        <geom name="ball_geom" type="capsule" fromto="0 0 0 0 0 0.3" size="0.03" mass="0.8"/>
        <body name="hinge_link" pos="0 0.02 0.3" euler="-0.3 0.4 0.1">
          <joint name="hinge" type="hinge" axis="0.3 0.5 0.81" range="-2.0 2.0"/>
          <geom name="hinge_geom" type="cylinder" fromto="0 0 0 0 0 0.2" size="0.025" mass="0.5"/>
          <body name="slide_link" pos="0.01 0 0.2" euler="0.5 -0.2 0.3">
            <joint name="slide" type="slide" axis="1 0 0" range="-0.1 0.2"/>
            <geom name="slide_geom" type="box" size="0.04 0.02 0.02" mass="0.3"/>
            <body name="double_link" pos="0.05 0.01 0.02" euler="0.2 0.3 -0.4">
              <joint name="double_hinge" type="hinge" axis="0 1 0" range="-1.5 1.5"/>
              <joint name="double_slide" type="slide" axis="0 0 1" range="-0.05 0.05"/>
              <geom name="double_geom" type="sphere" size="0.03" mass="0.2"/>
              <site name="tip" pos="0.04 0 0.02" euler="0 0.3 0"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
