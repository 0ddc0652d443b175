"""Drawings of a mission's hybrid automaton (``fctl graph``): ``describe`` says what the graph
holds (labels, a run's statistics, the DOT text), ``draw`` lays it out and writes DOT and
image files. ``rigidity``: the maths of a team's interaction graph (components, rigidity
matrices and their ranks) that ``fctl check`` applies to ``links``."""
