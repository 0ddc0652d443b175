"""The built-in drive models, one module each, registered like a user's (``fctl.registry.drives``).

- ``diffdrive``: two driven wheels on one axle, commands (v, omega): the paper's unicycle;
- ``omni``: holonomic, commands (vx, vy, omega) in the robot's frame;
- ``ackermann``: car-like, speed and steering angle, the bicycle model.
"""
