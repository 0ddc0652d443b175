# The setting of the paper's Fig. 7: a corridor narrowed by an obstacle to a passage that four
# robots side by side cannot pass but a column can.
#
# The team starts in a line abreast (R1 at y = 0, followers to its right at y = -0.8, -1.6,
# -2.4), heading +x; the leader R1 drives at 0.1 m/s along y = 0 for about 180 s (18 m).
#
# Corridor: walls along y = +0.7 and y = -3.3 from x = -1 to x = 19 (0.1 m thick, inner faces at
# +0.65 and -3.25: 3.9 m apart; the line abreast is 2.66 m wide with the robots' 0.128 m radius).
# The obstacle: a box on the lower wall from x = 7 to x = 11, reaching up to y = -0.65. The
# passage between it and the upper wall is y in [-0.65, +0.65]: 1.3 m wide, centred on the
# leader's line. The line abreast is twice as wide as that; a column (0.256 m wide) passes with
# 0.52 m to spare on each side. Every follower's straight line is blocked by the box, so all three
# have to fall in behind the leader before x = 7 and may spread out again after x = 11.
name: passage
ground: true
bounds: {xmin: -1.5, xmax: 19.5, ymin: -3.8, ymax: 1.2}

walls:
  - {start: [-1.0, 0.7], end: [19.0, 0.7], thickness: 0.1, height: 0.5}
  - {start: [-1.0, -3.3], end: [19.0, -3.3], thickness: 0.1, height: 0.5}

boxes:
  # x 7..11, y -3.25..-0.65
  - {center: [9.0, -1.95], size: [4.0, 2.6, 0.5], yaw: 0}

starts:
  R1: [0.0, 0.0, 0.0]
  R2: [0.0, -0.8, 0.0]
  R3: [0.0, -1.6, 0.0]
  R4: [0.0, -2.4, 0.0]
