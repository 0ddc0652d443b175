<?xml version="1.0"?>
<!--
  fctl small differential-drive robot (about 0.72 kg, 0.12 m x 0.12 m), for mixed teams with
  robots/diffdrive.urdf. Built on the same plan as that robot; the reasons given there hold here.

  Frames: the base frame sits at the midpoint of the wheel axle, wheel_radius (0.025 m) above
  the ground, x forward, y to the left, z up. robots/small_kinematic.urdf uses the same frame.

  Shape: a box chassis 0.12 x 0.12 x 0.08 m whose bottom is 0.02 m above the ground (as tall as
  diffdrive's, so the sensor rays of both robot types hit both bodies); the wheels, 0.016 m wide
  at y = +-0.05 m, sit in wells inside the chassis outline, so the box is the whole footprint.
  The wheel tops (0.05 m) stay below the sensor heights (0.075 m and up).

  Balance: one passive caster 0.045 m behind the axle; the centre of mass is 0.014 m behind the
  axle and 0.033 m above the ground, so the caster carries about 30 % of the weight and the robot
  tips forward only when braking harder than about 4 m/s^2, or when the wheel motors brake with
  more than about 0.048 N m each. robots/small.yaml sets accel_max to 0.8 m/s^2 and the motors
  to 0.03 N m.

  Friction as on diffdrive: rubber wheels (1.0), a caster that only slides (0.0).
-->
<robot name="fctl_small">
  <material name="body"><color rgba="0.85 0.35 0.25 1"/></material>
  <material name="tyre"><color rgba="0.10 0.10 0.10 1"/></material>
  <material name="steel"><color rgba="0.70 0.70 0.70 1"/></material>
  <material name="front"><color rgba="0.95 0.75 0.10 1"/></material>

  <link name="base_link">
    <!-- Plastic shell, battery and board: 0.6 kg with the battery low and behind the axle; the
         box inertia of 0.12 x 0.12 x 0.08 m. -->
    <inertial>
      <origin xyz="-0.015 0 0.01" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00104" ixy="0" ixz="0" iyy="0.00104" iyz="0" izz="0.00144"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <geometry><box size="0.12 0.12 0.08"/></geometry>
      <material name="body"/>
    </visual>
    <!-- A marker on the front half of the lid, so renders show the heading. -->
    <visual>
      <origin xyz="0.04 0 0.076" rpy="0 0 0"/>
      <geometry><box size="0.03 0.07 0.002"/></geometry>
      <material name="front"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <geometry><box size="0.12 0.12 0.08"/></geometry>
    </collision>
    <contact>
      <lateral_friction value="0.5"/>
      <restitution value="0.0"/>
    </contact>
  </link>

  <!-- Wheels: radius 0.025 m, 0.016 m wide, 0.05 kg with the gearmotor; axle along y.
       Inertia about the axle: the wheel's own m r^2 / 2 = 1.6e-5 plus the rotor seen through
       a 24:1 gearbox, 2e-7 kg m^2 x 24^2 = 1.15e-4, so 1.3e-4 kg m^2 (diffdrive explains why
       the reflected inertia matters to PyBullet's solver). Measured with the tracking tests of
       tests/sim/test_build.py (240 Hz, 10 solver iterations): 30 s straight at 0.2 m/s drifts
       5.0 mm / 0.0013 rad, a tight turn (0.4 m/s, 2 rad/s) 0.0014 rad; with 1e-4 the straight
       run drifts less (3.3 mm / 0.0004 rad) but the tight turn 0.0024 rad, with 2e-4 the
       straight run 6.0 mm / 0.0018 rad. ixx = izz = 0.66e-4 only to satisfy the triangle
       inequality PyBullet checks (ixx + izz >= iyy). The collision cylinder is a 2 mm disc on
       the wheel's centre plane, as on diffdrive. -->
  <link name="left_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.000066" ixy="0" ixz="0" iyy="0.00013" iyz="0" izz="0.000066"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.025" length="0.016"/></geometry>
      <material name="tyre"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.025" length="0.002"/></geometry>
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
    <origin xyz="0 0.05 0" rpy="0 0 0"/>
    <!-- Positive rotation about +y rolls the robot forward (+x). -->
    <axis xyz="0 1 0"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <link name="right_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.000066" ixy="0" ixz="0" iyy="0.00013" iyz="0" izz="0.000066"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.025" length="0.016"/></geometry>
      <material name="tyre"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.025" length="0.002"/></geometry>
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
    <origin xyz="0 -0.05 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <!-- Passive ball caster, 0.01 m radius, touching the ground 0.045 m behind the axle; rigid
       and frictionless, as on diffdrive. -->
  <link name="caster">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="0.0000008" ixy="0" ixz="0" iyy="0.0000008" iyz="0" izz="0.0000008"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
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
    <origin xyz="-0.045 0 -0.015" rpy="0 0 0"/>
  </joint>
</robot>
