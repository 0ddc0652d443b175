<?xml version="1.0"?>
<!--
  The fctl differential-drive robot as one rigid link, for kinematic runs, where poses are
  written every tick and nothing rolls.

  Same frame as robots/diffdrive.urdf: origin at the midpoint of the wheel axle, 0.035 m above
  the ground, x forward. The collision shape is the chassis box 0.18 x 0.18 x 0.08 m, which
  covers the whole footprint (the wheels sit in wells inside it), so rays at sensor height hit
  exactly where they hit the wheeled robot; a box is also the cheapest shape to ray-test. The
  visuals repeat the wheeled robot's, so renders of both modes look the same.

  fctl.sim.build creates kinematic robots as static bodies, so physics steps never move them.
-->
<robot name="fctl_diffdrive_kinematic">
  <material name="body"><color rgba="0.20 0.45 0.80 1"/></material>
  <material name="tyre"><color rgba="0.10 0.10 0.10 1"/></material>
  <material name="steel"><color rgba="0.70 0.70 0.70 1"/></material>
  <material name="front"><color rgba="0.95 0.75 0.10 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.00485" ixy="0" ixz="0" iyy="0.00485" iyz="0" izz="0.0081"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><box size="0.18 0.18 0.08"/></geometry>
      <material name="body"/>
    </visual>
    <visual>
      <origin xyz="0.06 0 0.066" rpy="0 0 0"/>
      <geometry><box size="0.04 0.10 0.002"/></geometry>
      <material name="front"/>
    </visual>
    <visual>
      <origin xyz="0 0.075 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.035" length="0.02"/></geometry>
      <material name="tyre"/>
    </visual>
    <visual>
      <origin xyz="0 -0.075 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.035" length="0.02"/></geometry>
      <material name="tyre"/>
    </visual>
    <visual>
      <origin xyz="-0.07 0 -0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.015"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><box size="0.18 0.18 0.08"/></geometry>
    </collision>
  </link>
</robot>
