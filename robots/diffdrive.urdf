<?xml version="1.0"?>
<!--
  fctl differential-drive lab robot (about 1.5 kg, 0.18 m x 0.18 m).

  Frames: the base frame sits at the midpoint of the wheel axle, wheel_radius (0.035 m) above
  the ground, x forward, y to the left, z up. The unicycle pose (x, y, theta) that fctl reports
  is this frame's. robots/diffdrive_kinematic.urdf uses the same frame.

  Shape: a box chassis 0.18 x 0.18 x 0.08 m whose bottom is 0.02 m above the ground; the two
  driven wheels sit in wells inside the chassis outline (links of one body do not collide with
  each other), so the box is the whole footprint and rays at sensor height (0.08 m) see the
  same box as on the kinematic body. The wheel tops (0.07 m) stay below that height, so ray
  tests never reach the wheel cylinders, which are three times as expensive to test as boxes.

  Balance: one passive caster 0.07 m behind the axle; the robot's centre of mass is 0.019 m
  behind the axle and 0.039 m above the ground, so the caster carries a quarter of the weight
  and the robot tips forward only when braking harder than about 4.8 m/s^2, or when the wheel
  motors brake with more than about 0.14 N m each (their reaction torque pitches the chassis
  nose-down). robots/diffdrive.yaml sets accel_max to 1 m/s^2 and the motors to 0.1 N m.

  Friction lives here, in <contact>, so every program that loads the file drives the same
  robot: rubber wheels (1.0), a caster that only slides (0.0).
-->
<robot name="fctl_diffdrive">
  <material name="body"><color rgba="0.20 0.45 0.80 1"/></material>
  <material name="tyre"><color rgba="0.10 0.10 0.10 1"/></material>
  <material name="steel"><color rgba="0.70 0.70 0.70 1"/></material>
  <material name="front"><color rgba="0.95 0.75 0.10 1"/></material>

  <link name="base_link">
    <!-- Aluminium plate, battery and electronics: 1.25 kg with the battery low and behind the
         axle, the box inertia of 0.18 x 0.18 x 0.08 m. -->
    <inertial>
      <origin xyz="-0.02 0 0.005" rpy="0 0 0"/>
      <mass value="1.25"/>
      <inertia ixx="0.004042" ixy="0" ixz="0" iyy="0.004042" iyz="0" izz="0.00675"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><box size="0.18 0.18 0.08"/></geometry>
      <material name="body"/>
    </visual>
    <!-- A marker on the front half of the lid, so renders show the heading. -->
    <visual>
      <origin xyz="0.06 0 0.066" rpy="0 0 0"/>
      <geometry><box size="0.04 0.10 0.002"/></geometry>
      <material name="front"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><box size="0.18 0.18 0.08"/></geometry>
    </collision>
    <contact>
      <lateral_friction value="0.5"/>
      <restitution value="0.0"/>
    </contact>
  </link>

  <!-- Wheels: radius 0.035 m, 0.02 m wide, 0.1 kg with the gearmotor; axle along y.
       Inertia about the axle: the wheel's own m r^2 / 2 = 6.1e-5 plus the motor rotor seen
       through the gearbox, 4e-7 kg m^2 x 50^2 = 1e-3 kg m^2. That reflected inertia is what
       makes a geared wheel hold its speed; it also keeps PyBullet's iterative solver from
       leaving the wheel motors short of their targets (with 10 solver iterations and the bare
       wheel, the wheels ran 0.07 % and 0.10 % slow, and the robot drifted 0.014 rad in 30 s of
       driving straight; with it, 0.0007 rad). ixx = izz = 0.51e-3 only to satisfy the triangle
       inequality PyBullet checks (ixx + izz >= iyy).
       The collision cylinder is a 2 mm disc on the wheel's centre plane. A rigid cylinder as
       wide as the tyre touches the ground at one edge or the other, picked by rounding, which
       moves the centre of rotation by up to half the width: 9 mm of drift per turn in place,
       where the disc drifts 1 mm. A real tyre's contact patch is centred, like the disc's. -->
  <link name="left_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.00051" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.00051"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.035" length="0.02"/></geometry>
      <material name="tyre"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.035" length="0.002"/></geometry>
    </collision>
    <contact>
      <lateral_friction value="1.0"/>
      <rolling_friction value="0.0"/>
      <spinning_friction value="0.0"/>
      <restitution value="0.0"/>
    </contact>
  </link>
  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="left_wheel"/>
    <origin xyz="0 0.075 0" rpy="0 0 0"/>
    <!-- Positive rotation about +y rolls the robot forward (+x). -->
    <axis xyz="0 1 0"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <link name="right_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.00051" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.00051"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.035" length="0.02"/></geometry>
      <material name="tyre"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.035" length="0.002"/></geometry>
    </collision>
    <contact>
      <lateral_friction value="1.0"/>
      <rolling_friction value="0.0"/>
      <spinning_friction value="0.0"/>
      <restitution value="0.0"/>
    </contact>
  </link>
  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="right_wheel"/>
    <origin xyz="0 -0.075 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <!-- Passive ball caster, 0.015 m radius, touching the ground 0.07 m behind the axle. It is
       rigid and frictionless: it carries weight and slides, which is what a ball caster does
       to the robot's planar motion. -->
  <link name="caster">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.0000045" ixy="0" ixz="0" iyy="0.0000045" iyz="0" izz="0.0000045"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.015"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.015"/></geometry>
    </collision>
    <contact>
      <lateral_friction value="0.0"/>
      <rolling_friction value="0.0"/>
      <spinning_friction value="0.0"/>
      <restitution value="0.0"/>
    </contact>
  </link>
  <joint name="caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="caster"/>
    <origin xyz="-0.07 0 -0.02" rpy="0 0 0"/>
  </joint>
</robot>
