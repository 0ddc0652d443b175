# A single long straight wall, for Proposition 3 (eq. (11)): a contour "sufficiently long and
# linear" for a robot near its middle.
#
# The wall runs along the x axis from x = -15 to x = 15 (30 m), 0.1 m thick (faces at
# y = +-0.05), 0.5 m tall. The start R1 parks a leader far from it (25, 5); the start A puts a
# robot 0.6 m from the wall's centre line (0.55 m from its face), facing it.
name: long_wall
ground: true
bounds: {xmin: -4.0, xmax: 27.0, ymin: -1.0, ymax: 6.0}

walls:
  - {start: [-15.0, 0.0], end: [15.0, 0.0], thickness: 0.1, height: 0.5}

starts:
  R1: [25.0, 5.0, 0.0]
  A: [0.0, 0.6, -1.4708]
