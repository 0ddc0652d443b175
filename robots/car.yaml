# A car-like robot (fctl.drives.ackermann): about 2 kg, 0.34 m x 0.14 m x 0.08 m, rear-wheel
# drive, steered front wheels. Geometry and frames are described in car.urdf; the pose is the
# rear axle's centre. Units: m, m/s, rad/s, m/s^2, N m; angles in rad or with a unit.
name: car
drive: ackermann
urdf: car.urdf
kinematic_urdf: car_kinematic.urdf

wheel_radius: 0.035
track_width: 0.16          # rear wheel centre to rear wheel centre
radius: 0.30               # circumscribed radius about the rear axle of the 0.34 m x 0.14 m body
height: 0.10

wheelbase: 0.25
steer_max: 30 deg          # tightest circle: wheelbase / tan(30 deg) = 0.43 m
steer_rate_max: 3.0        # rad/s of the steering angle
v_max: 0.6
omega_max: 2.0
accel_max: 1.0
alpha_max: 6.0             # not used by the car: the steering rate limits the turn rate's change
wheel_torque_max: 0.2

rear_left_wheel_joint: rear_left_wheel_joint
rear_right_wheel_joint: rear_right_wheel_joint
front_left_steer_joint: front_left_steer_joint
front_right_steer_joint: front_right_steer_joint
front_left_wheel_joint: front_left_wheel_joint
front_right_wheel_joint: front_right_wheel_joint

sensor_height: 0.08
neighbour_mount: {x: 0.12, z: 0.09}    # on the lid, mid-body
obstacle_mount: {x: 0.295, z: 0.08}    # 5 mm ahead of the front face
