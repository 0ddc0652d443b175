<?xml version="1.0"?>
<!--
  The fctl omnidirectional robot for kinematic runs (the same body, fixed-base). Base frame at the centre of the chassis, 0.03 m (the
  wheels' axle height) above the ground, x forward; the chassis box 0.18 x 0.18 x 0.10 m rests
  on the ground. The omni wheels are not modelled: fctl.drives.omni drives the chassis as a
  velocity-controlled planar base gliding without friction. fctl.sim.build
  creates kinematic robots as static bodies.
-->
<robot name="fctl_omni_kinematic">
  <material name="body"><color rgba="0.25 0.60 0.40 1"/></material>
  <material name="front"><color rgba="0.95 0.75 0.10 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.00530" ixy="0" ixz="0" iyy="0.00530" iyz="0" izz="0.0081"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.18 0.18 0.10"/></geometry>
      <material name="body"/>
    </visual>
    <visual>
      <origin xyz="0.06 0 0.0705" rpy="0 0 0"/>
      <geometry><box size="0.04 0.10 0.002"/></geometry>
      <material name="front"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.18 0.18 0.10"/></geometry>
    </collision>
  </link>
</robot>
