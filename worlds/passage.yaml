# The setting of the paper's Fig. 7: a passage narrowed by an obstacle, which four robots side by
# side 0.8 m apart cannot pass but a column can.
#
# The team starts in a line abreast (R1 at y = 0, followers to its right at y = -0.8, -1.6,
# -2.4), heading +x; the leader R1 drives at 0.1 m/s along y = 0, reaching the passage at
# t = 70 s (x = 7) and leaving it at t = 110 s (x = 11), the interval over which the paper's
# obstacle avoidance is active.
#
# Two blocks, 4 m long (x = 7 .. 11), leave a gap y in [-0.65, +0.65]: 1.3 m wide, centred on
# the leader's line. The line abreast is 2.66 m wide including the robots' 0.128 m radius, twice
# the gap; a column (0.256 m wide) passes with 0.52 m to spare on each side. The lower block
# (down to y = -3.25) stands in every follower's straight line, so all three must fall in
# behind the leader before x = 7, and may spread out again after x = 11. Nothing else is near
# the route, so a robot's obstacle sensor sees these blocks only around the passage.
name: passage
ground: true
bounds: {xmin: -1.5, xmax: 22.0, ymin: -4.0, ymax: 8.0}

boxes:
  # x 7..11, y +0.65..+1.65
  - {center: [9.0, 1.15], size: [4.0, 1.0, 0.5], yaw: 0}
  # x 7..11, y -3.25..-0.65
  - {center: [9.0, -1.95], size: [4.0, 2.6, 0.5], yaw: 0}

starts:
  R1: [0.0, 0.0, 0.0]
  R2: [0.0, -0.8, 0.0]
  R3: [0.0, -1.6, 0.0]
  R4: [0.0, -2.4, 0.0]
