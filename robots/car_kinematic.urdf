<?xml version="1.0"?>
<!--
  The fctl car-like robot for kinematic runs (one rigid link, fixed-base): about 2 kg, a 0.34 m x 0.14 m x 0.08 m chassis, wheelbase 0.25 m,
  track 0.16 m, wheels of radius 0.035 m. Base frame at the centre of the rear axle, 0.035 m
  above the ground, x forward: the pose of the bicycle model (fctl.drives.ackermann). fctl.sim.build creates
  kinematic robots as static bodies.
-->
<robot name="fctl_car_kinematic">
  <material name="body"><color rgba="0.80 0.30 0.25 1"/></material>
  <material name="tyre"><color rgba="0.10 0.10 0.10 1"/></material>
  <material name="front"><color rgba="0.95 0.75 0.10 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0.125 0 0.025" rpy="0 0 0"/>
      <mass value="2.1"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.018" iyz="0" izz="0.02"/>
    </inertial>
    <visual><origin xyz="0.12 0 0.025" rpy="0 0 0"/><geometry><box size="0.34 0.14 0.08"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0.23 0 0.066" rpy="0 0 0"/><geometry><box size="0.04 0.10 0.002"/></geometry><material name="front"/></visual>
    <collision><origin xyz="0.12 0 0.025" rpy="0 0 0"/><geometry><box size="0.34 0.14 0.08"/></geometry></collision>
  </link>
</robot>
