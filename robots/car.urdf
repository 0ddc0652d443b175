<?xml version="1.0"?>
<!--
  The fctl car-like robot: about 2 kg, a 0.34 m x 0.14 m x 0.08 m chassis, wheelbase 0.25 m,
  track 0.16 m, wheels of radius 0.035 m. Base frame at the centre of the rear axle, 0.035 m
  above the ground, x forward: the pose of the bicycle model (fctl.drives.ackermann).
  Rear wheels driven (velocity motors), front wheels on steering knuckles (position motors),
  rolling freely. The chassis bottom is 0.02 m above the ground; links of one body do not collide.
-->
<robot name="fctl_car">
  <material name="body"><color rgba="0.80 0.30 0.25 1"/></material>
  <material name="tyre"><color rgba="0.10 0.10 0.10 1"/></material>
  <material name="front"><color rgba="0.95 0.75 0.10 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0.125 0 0.025" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.018" iyz="0" izz="0.02"/>
    </inertial>
    <visual><origin xyz="0.12 0 0.025" rpy="0 0 0"/><geometry><box size="0.34 0.14 0.08"/></geometry><material name="body"/></visual>
    <visual><origin xyz="0.23 0 0.066" rpy="0 0 0"/><geometry><box size="0.04 0.10 0.002"/></geometry><material name="front"/></visual>
    <collision><origin xyz="0.12 0 0.025" rpy="0 0 0"/><geometry><box size="0.34 0.14 0.08"/></geometry></collision>
  </link>
  <link name="rear_left_wheel">
    <inertial><mass value="0.05"/><inertia ixx="0.0000175" ixy="0" ixz="0" iyy="0.0000306" iyz="0" izz="0.0000175"/></inertial>
    <visual><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.035" length="0.025"/></geometry><material name="tyre"/></visual>
    <collision><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.035" length="0.025"/></geometry></collision>
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/><spinning_friction value="0.0"/></contact>
  </link>
  <joint name="rear_left_wheel_joint" type="continuous">
    <parent link="base_link"/><child link="rear_left_wheel"/>
    <origin xyz="0 0.08 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <link name="rear_right_wheel">
    <inertial><mass value="0.05"/><inertia ixx="0.0000175" ixy="0" ixz="0" iyy="0.0000306" iyz="0" izz="0.0000175"/></inertial>
    <visual><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.035" length="0.025"/></geometry><material name="tyre"/></visual>
    <collision><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.035" length="0.025"/></geometry></collision>
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/><spinning_friction value="0.0"/></contact>
  </link>
  <joint name="rear_right_wheel_joint" type="continuous">
    <parent link="base_link"/><child link="rear_right_wheel"/>
    <origin xyz="0 -0.08 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <link name="front_left_knuckle">
    <inertial><mass value="0.02"/><inertia ixx="0.000002" ixy="0" ixz="0" iyy="0.000002" iyz="0" izz="0.000002"/></inertial>
  </link>
  <joint name="front_left_steer_joint" type="revolute">
    <parent link="base_link"/><child link="front_left_knuckle"/>
    <origin xyz="0.25 0.08 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.7" upper="0.7" effort="1.0" velocity="10"/>
  </joint>
  <link name="front_left_wheel">
    <inertial><mass value="0.05"/><inertia ixx="0.0000175" ixy="0" ixz="0" iyy="0.0000306" iyz="0" izz="0.0000175"/></inertial>
    <visual><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.035" length="0.025"/></geometry><material name="tyre"/></visual>
    <collision><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.035" length="0.025"/></geometry></collision>
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/><spinning_friction value="0.0"/></contact>
  </link>
  <joint name="front_left_wheel_joint" type="continuous">
    <parent link="front_left_knuckle"/><child link="front_left_wheel"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <link name="front_right_knuckle">
    <inertial><mass value="0.02"/><inertia ixx="0.000002" ixy="0" ixz="0" iyy="0.000002" iyz="0" izz="0.000002"/></inertial>
  </link>
  <joint name="front_right_steer_joint" type="revolute">
    <parent link="base_link"/><child link="front_right_knuckle"/>
    <origin xyz="0.25 -0.08 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.7" upper="0.7" effort="1.0" velocity="10"/>
  </joint>
  <link name="front_right_wheel">
    <inertial><mass value="0.05"/><inertia ixx="0.0000175" ixy="0" ixz="0" iyy="0.0000306" iyz="0" izz="0.0000175"/></inertial>
    <visual><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.035" length="0.025"/></geometry><material name="tyre"/></visual>
    <collision><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.035" length="0.025"/></geometry></collision>
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/><spinning_friction value="0.0"/></contact>
  </link>
  <joint name="front_right_wheel_joint" type="continuous">
    <parent link="front_right_knuckle"/><child link="front_right_wheel"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
</robot>
