# The setting of the paper's Fig. 6: a long straight wall the formation approaches at a shallow
# angle, so that only the outermost robot has to give way.
#
# The team starts in a line abreast on the y-axis (R1 at y = 0, R4 at y = -2.4, 0.8 m apart),
# heading +x, and the leader R1 drives straight along y = 0.
#
# The wall runs from (1, -3.3) to (16, -2.3): 15 m long, rising 1 m, 3.8 degrees to the team's
# heading; 0.1 m thick, 0.5 m tall (above every sensor). Along R4's line y = -2.4:
#   - at the start, R4 is 0.85 m from the wall's near face: within the obstacle sensor's 1.5 m
#     range from the first metre on;
#   - a robot of radius 0.128 m driving straight on y = -2.4 touches the wall at x = 11.8;
#   - at the wall's end, x = 16, its face is at y = -2.25, 0.15 m past R4's line: R4's centre
#     has to be 0.28 m or more to the left of its place in the formation (0.38 m for a 0.1 m
#     margin), which still leaves 0.42 m between R3 and R4 centres (0.16 m between their edges).
# R3 (y = -1.6) keeps its centre 0.65 m from the wall's face and never has to avoid it.
# After x = 16 the way is clear and R4 can return to its place.
name: wall
ground: true
bounds: {xmin: -1.0, xmax: 20.0, ymin: -4.0, ymax: 1.0}

walls:
  - {start: [1.0, -3.3], end: [16.0, -2.3], thickness: 0.1, height: 0.5}

starts:
  R1: [0.0, 0.0, 0.0]
  R2: [0.0, -0.8, 0.0]
  R3: [0.0, -1.6, 0.0]
  R4: [0.0, -2.4, 0.0]
