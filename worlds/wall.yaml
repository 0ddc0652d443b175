# The setting of the paper's Fig. 6: a long straight wall the formation approaches at a shallow
# angle, so that only the outermost robot has to give way.
#
# The team starts in a line abreast on the y-axis (R1 at y = 0, R4 at y = -2.4, 0.8 m apart),
# heading +x, and the leader R1 drives straight along y = 0.
#
# The wall runs from (1, -3.25) to (14.5, -2.45): 13.5 m long, rising 0.8 m, 3.4 degrees to
# the team's heading; 0.1 m thick (near face 0.05 m above its centre line), 0.5 m tall (above
# every sensor). Along R4's line y = -2.4:
#   - at the start, R4's centre is 1.28 m from the wall's near end: within the obstacle
#     sensor's 1.5 m range from the start;
#   - a robot of radius 0.128 m driving straight on y = -2.4 touches the wall at x = 12.3;
#   - at the wall's end, x = 14.5, its face is at y = -2.40, on R4's line: R4's centre has to be
#     0.128 m or more to the left of its place in the formation (0.228 m for a 0.1 m margin),
#     which leaves it a lane 0.8 m wide between R3's centre and the wall's face.
# R3 (y = -1.6) keeps its centre 0.8 m or more from the wall's face and never has to avoid it.
# After x = 14.5 the way is clear and R4 can return to its place.
#
# (An earlier version rose to y = -2.3 at x = 16, leaving R4 a lane of only 0.65 m between R3
# and the wall: the eq. (12) blends of Fig. 6 all collided there, see docs/reproduction.md.)
name: wall
ground: true
bounds: {xmin: -1.0, xmax: 20.0, ymin: -4.0, ymax: 1.0}

walls:
  - {start: [1.0, -3.25], end: [14.5, -2.45], thickness: 0.1, height: 0.5}

starts:
  R1: [0.0, 0.0, 0.0]
  R2: [0.0, -0.8, 0.0]
  R3: [0.0, -1.6, 0.0]
  R4: [0.0, -2.4, 0.0]
