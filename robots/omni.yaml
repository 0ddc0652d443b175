# An omnidirectional (holonomic) robot: 1.5 kg, 0.18 m x 0.18 m x 0.10 m, a square chassis on
# omni wheels (fctl.drives.omni: a velocity-controlled planar base in physics, no wheel joints).
# Units: m, m/s, rad/s, m/s^2, rad/s^2.
name: omni
drive: omni
urdf: omni.urdf
kinematic_urdf: omni_kinematic.urdf

wheel_radius: 0.03         # the base frame's height above the ground (the wheels' axles)
track_width: 0.15          # wheel centre to wheel centre, left to right
radius: 0.128              # circumscribed radius of the 0.18 m square footprint
height: 0.10

v_max: 0.5                 # speed in any direction
omega_max: 3.0
accel_max: 1.0
alpha_max: 6.0

sensor_height: 0.08
neighbour_mount: {x: 0.0, z: 0.09}
obstacle_mount: {x: 0.095, z: 0.08}
