# Flat ground for the swarm family's lattice (missions/examples/swarm/swarm_lattice*.mission):
# 100 columns of 100 robots 0.8 m apart start from (0, 0) back to x = -100 m and down to
# y = -79.2 m, and drive 8 m in +x. The bounds leave a few metres around that.
name: swarm_open
ground: true
bounds: {xmin: -105, xmax: 12, ymin: -83, ymax: 3}
