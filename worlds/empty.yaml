# Flat ground and nothing else: for formation keeping without obstacles and for theory tests.
# xmin = -4 holds the teams that start behind the origin (fig5_serial: R4 at x = -2.8).
name: empty
ground: true
bounds: {xmin: -4, xmax: 20, ymin: -5, ymax: 3}

# The paper's four-robot team in a line abreast, 0.8 m apart, all heading +x; R1 leads, the
# followers to its right.
starts:
  R1: [0.0, 0.0, 0.0]
  R2: [0.0, -0.8, 0.0]
  R3: [0.0, -1.6, 0.0]
  R4: [0.0, -2.4, 0.0]
