"""A native 2-D world for kinematic runs: obstacles and robot footprints as planar shapes at
the heights rays are cast, a uniform spatial hash as the broad phase, and ray casts in compiled
code (numba, the ``fast`` extra) with a pure-numpy reference of the same computation.

The pieces, one job each:

- ``shapes``: ``Shapes``, planar primitives (edges and circles) tagged with their body;
- ``urdf``: a robot's collision geometry read from its URDF, in its base frame;
- ``section``: cross-sections at a height, of the world's obstacles and of a robot's geometry;
- ``grid``: the spatial hash (static obstacles binned once, robots re-binned each tick);
- ``cast``: first hits of rays, numpy reference; ``compiled``: its numba twin;
- ``world``: ``World2D``, a scene at any number of heights, robots posed each tick.

Nothing here imports PyBullet: the agreement with it is measured by tests/world2d and
bench/world2d_agreement.py.
"""
