# A smaller, lighter differential-drive robot for mixed teams: 0.72 kg, 0.12 m x 0.12 m x 0.08 m,
# two driven wheels and a rear ball caster. Geometry and frames are described in small.urdf;
# the numbers here must agree with it (fctl.sim.build checks the wheel radius and track width
# when it loads the URDF). Units: m, m/s, rad/s, m/s^2, rad/s^2, N m.
name: small
urdf: small.urdf
kinematic_urdf: small_kinematic.urdf

wheel_radius: 0.025
track_width: 0.10          # wheel centre to wheel centre
radius: 0.085              # circumscribed radius of the 0.12 m square footprint
height: 0.10               # top of the chassis above the ground (as tall as diffdrive: see below)

# Smaller gearmotors: wheel_speed_max * wheel_radius = 0.5 m/s, a little above v_max; turning
# on the spot at omega_max needs 10 rad/s at the wheels.
v_max: 0.4
omega_max: 5.0
wheel_speed_max: 20.0      # about 190 rpm
accel_max: 0.8
alpha_max: 8.0
wheel_torque_max: 0.03     # per wheel; see below

# Why 0.03 N m: braking reaction torque pitches the chassis nose-down, and beyond 2 x 0.048 N m
# it overcomes the weight's moment about the axle (0.72 kg, centre of mass 0.014 m behind it).
# 0.03 N m still gives about 2.1 m/s^2 (the wheels' reflected inertia included), above accel_max.

left_wheel_joint: left_wheel_joint
right_wheel_joint: right_wheel_joint

# The chassis spans 0.02 m to 0.10 m above the ground like diffdrive's, so the rays of either
# type (0.075 m to 0.09 m) hit the other type's box: a team of both sees each other. The mounts
# sit lower and further forward than diffdrive's, on the smaller body.
sensor_height: 0.075
neighbour_mount: {x: 0.02, z: 0.085}   # on the lid, 2 cm ahead of the axle
obstacle_mount: {x: 0.065, z: 0.075}   # 5 mm ahead of the front face, so rays start outside the body
