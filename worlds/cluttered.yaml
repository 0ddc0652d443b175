# An open field with scattered obstacles of every kind, for a leader following waypoints.
#
# Suggested waypoints (kept clear by at least 1.2 m everywhere along the straight segments
# between them, so a column or a tight formation fits):
#   (0, 0) -> (3, 0) -> (6, 1.5) -> (9, -0.5) -> (12, 0.5)
# Obstacles sit on both sides of that route, closest first to the followers of a line abreast
# (which have to break formation or take a side), and one concave polygon (an L) shows the
# contour fitting a corner.
name: cluttered
ground: true
bounds: {xmin: -3.5, xmax: 14.0, ymin: -4.5, ymax: 4.5}

boxes:
  - {center: [2.0, -2.2], size: [0.6, 0.6, 0.5]}
  - {center: [5.0, 3.2], size: [0.8, 0.4, 0.5], yaw: 30 deg}
  - {center: [7.5, -2.5], size: [1.0, 0.5, 0.5], yaw: -20 deg}
  - {center: [11.0, 2.6], size: [0.5, 1.2, 0.5], yaw: 10 deg}

cylinders:
  - {center: [4.0, -1.7], radius: 0.3, height: 0.5}
  - {center: [2.0, 2.0], radius: 0.25, height: 0.5}
  - {center: [8.0, 2.9], radius: 0.4, height: 0.5}
  - {center: [10.5, -2.5], radius: 0.3, height: 0.5}

polygons:
  # An L opening towards the route: concave, its inner corner at (6.0, -2.6).
  - points: [[5.2, -2.6], [6.0, -2.6], [6.0, -3.6], [6.6, -3.6], [6.6, -2.0], [5.2, -2.0]]
    height: 0.5

starts:
  # A column behind the leader, 0.8 m apart, heading +x.
  R1: [0.0, 0.0, 0.0]
  R2: [-0.8, 0.0, 0.0]
  R3: [-1.6, 0.0, 0.0]
  R4: [-2.4, 0.0, 0.0]
