# The fctl differential-drive lab robot: 1.5 kg, 0.18 m x 0.18 m x 0.10 m, two driven wheels and
# a rear ball caster. Geometry and frames are described in diffdrive.urdf; the numbers here must
# agree with it (fctl.sim.build checks the wheel radius and track width when it loads the URDF).
# Units: m, m/s, rad/s, m/s^2, rad/s^2, N m.
name: diffdrive
urdf: diffdrive.urdf
kinematic_urdf: diffdrive_kinematic.urdf

wheel_radius: 0.035
track_width: 0.15          # wheel centre to wheel centre
radius: 0.128              # circumscribed radius of the 0.18 m square footprint
height: 0.10               # top of the chassis above the ground

# Limits of a small geared-motor robot. wheel_speed_max * wheel_radius = 0.56 m/s, a little
# above v_max, so full speed straight ahead is reachable; turning at speed is wheel-limited.
v_max: 0.5
omega_max: 4.0
wheel_speed_max: 16.0      # about 150 rpm
accel_max: 1.0
alpha_max: 6.0
wheel_torque_max: 0.1      # per wheel; see below

# Why 0.1 N m: the motors' reaction torque pitches the chassis nose-down when they brake, and
# beyond 2 x 0.14 N m it overcomes the weight's moment about the axle (the centre of mass is
# 0.019 m behind it): a step stop from 0.5 m/s with 0.2 N m tipped the robot 14 degrees onto its
# nose. 0.1 N m still gives 1.8 m/s^2, above accel_max; accelerating at accel_max takes 0.055.

left_wheel_joint: left_wheel_joint
right_wheel_joint: right_wheel_joint

# Sensors look between the wheel tops (0.07 m) and the chassis top (0.10 m): rays at these
# heights hit the chassis box, never the wheels, on both the wheeled and the kinematic body.
sensor_height: 0.08
neighbour_mount: {x: 0.0, z: 0.09}     # on the lid, at the axle centre
obstacle_mount: {x: 0.095, z: 0.08}    # 5 mm ahead of the front face, so rays start outside the body
