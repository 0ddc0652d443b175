# The omni robot with limits so large that no command saturates: the setting in which the
# formation families' results (consensus, distance, bearing; docs/families.md) are stated, for
# the theory missions. Body, URDFs and sensor mounts are those of omni.yaml; only the limits
# differ. Physics runs track the commanded twist exactly in free space (fctl.drives.omni).
name: ideal_omni
drive: omni
urdf: omni.urdf
kinematic_urdf: omni_kinematic.urdf

wheel_radius: 0.03
track_width: 0.15
radius: 0.128
height: 0.10

v_max: 1.0e+3
omega_max: 1.0e+3
accel_max: 1.0e+6
alpha_max: 1.0e+6

sensor_height: 0.08
neighbour_mount: {x: 0.0, z: 0.09}
obstacle_mount: {x: 0.095, z: 0.08}
