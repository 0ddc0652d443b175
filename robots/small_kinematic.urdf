<?xml version="1.0"?>
<!--
  The fctl small robot as one rigid link, for kinematic runs, where poses are written every
  tick and nothing rolls.

  Same frame as robots/small.urdf: origin at the midpoint of the wheel axle, 0.025 m above the
  ground, x forward. The collision shape is the chassis box 0.12 x 0.12 x 0.08 m, which covers
  the whole footprint, so rays at sensor height hit exactly where they hit the wheeled robot.
  The visuals repeat the wheeled robot's, so renders of both modes look the same.
-->
<robot name="fctl_small_kinematic">
  <material name="body"><color rgba="0.85 0.35 0.25 1"/></material>
  <material name="tyre"><color rgba="0.10 0.10 0.10 1"/></material>
  <material name="steel"><color rgba="0.70 0.70 0.70 1"/></material>
  <material name="front"><color rgba="0.95 0.75 0.10 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.72"/>
      <inertia ixx="0.00125" ixy="0" ixz="0" iyy="0.00125" iyz="0" izz="0.00173"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <geometry><box size="0.12 0.12 0.08"/></geometry>
      <material name="body"/>
    </visual>
    <visual>
      <origin xyz="0.04 0 0.076" rpy="0 0 0"/>
      <geometry><box size="0.03 0.07 0.002"/></geometry>
      <material name="front"/>
    </visual>
    <visual>
      <origin xyz="0 0.05 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.025" length="0.016"/></geometry>
      <material name="tyre"/>
    </visual>
    <visual>
      <origin xyz="0 -0.05 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.025" length="0.016"/></geometry>
      <material name="tyre"/>
    </visual>
    <visual>
      <origin xyz="-0.045 0 -0.015" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <geometry><box size="0.12 0.12 0.08"/></geometry>
    </collision>
  </link>
</robot>
