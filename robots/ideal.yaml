# The diffdrive robot with limits so large that the controllers never saturate: the setting in
# which the paper's control laws are stated, for tests of the theory. Body, URDFs and sensors are
# those of diffdrive.yaml; only the limits differ. (In physics runs the wheels still slip beyond
# about 4.5 m/s^2 of acceleration: use kinematic dynamics for exact theory checks.)
name: ideal
urdf: diffdrive.urdf
kinematic_urdf: diffdrive_kinematic.urdf

wheel_radius: 0.035
track_width: 0.15
radius: 0.128
height: 0.10

v_max: 1.0e+3
omega_max: 1.0e+3
wheel_speed_max: 1.0e+6
accel_max: 1.0e+6
alpha_max: 1.0e+6
wheel_torque_max: 0.1

left_wheel_joint: left_wheel_joint
right_wheel_joint: right_wheel_joint

sensor_height: 0.08
neighbour_mount: {x: 0.0, z: 0.09}
obstacle_mount: {x: 0.095, z: 0.08}
