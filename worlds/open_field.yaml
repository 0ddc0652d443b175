# Flat ground and nothing else, bounded wide enough for missions/examples/thousand_platoons:
# 100 platoons of 10, 0.8 m apart, start from (0, 0) back to x = -21.2 m and down to y = -79.2 m,
# and the leader drives 2 m in 20 s. The bounds leave a few metres around that.
name: open_field
ground: true
bounds: {xmin: -25, xmax: 5, ymin: -83, ymax: 3}
