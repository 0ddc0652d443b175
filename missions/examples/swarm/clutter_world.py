"""Writes worlds/swarm_clutter.yaml: one obstacle in front of every platoon of the swarm family.

The platoons missions (``team N platoons size=5 spacing=1.6 head_beta0=75deg``) put platoon k's
head at (-k * 1.6 / tan(75deg), -k * 1.6), its four followers 1.6 m apart behind it, all heading
+x. Lane k (k >= 1; lane 0, the leader's, stays clear: the leader does not avoid) gets one
cylinder or box 2.5 m ahead of its head (4.5 m in odd lanes, so neighbouring lanes do not dodge
at the same time), 0.45-0.6 m to one side of the lane's centre line (the side alternating): the
column would pass it with a few centimetres to spare, its fans see it and it dodges. Seeded: the file is the same on every run.

    python missions/examples/swarm/clutter_world.py      # from the repository root
"""

from __future__ import annotations

import math
import random
from pathlib import Path

LANES = 2_000  # 10,000 robots in platoons of 5
SPACING = 1.6  # m: the lanes' and the columns' spacing
SLANT = SPACING / math.tan(math.radians(75.0))  # m: each head's start behind the one before
OUT = Path(__file__).resolve().parents[3] / "worlds" / "swarm_clutter.yaml"


def obstacle(k: int, rng: random.Random) -> str:
    x = -k * SLANT + 2.5 + 2.0 * (k % 2) + rng.uniform(0.0, 0.5)
    y = -k * SPACING + (1 if k % 4 < 2 else -1) * rng.uniform(0.45, 0.6)
    if k % 3 == 0:
        side, yaw = rng.uniform(0.35, 0.5), rng.uniform(-45.0, 45.0)
        return f"  - {{center: [{x:.3f}, {y:.3f}], size: [{side:.2f}, {side:.2f}, 0.5], yaw: {yaw:.0f} deg}}"
    return f"  - {{center: [{x:.3f}, {y:.3f}], radius: {rng.uniform(0.2, 0.3):.2f}, height: 0.5}}"


def main() -> None:
    rng = random.Random(21)
    lines = [obstacle(k, rng) for k in range(1, LANES)]
    boxes = [line for k, line in zip(range(1, LANES), lines, strict=True) if k % 3 == 0]
    cylinders = [line for k, line in zip(range(1, LANES), lines, strict=True) if k % 3 != 0]
    head = (
        "# The swarm family's cluttered world (missions/examples/swarm), written by\n"
        "# missions/examples/swarm/clutter_world.py: one obstacle 2.5-5 m ahead of each of 2,000\n"
        "# platoon lanes 1.6 m apart (lane 0, the leader's, clear), beside the lane's centre line.\n"
        "# The bounds hold 10,000 robots in platoons of 5 and the 15 m they drive.\n"
        "name: swarm_clutter\nground: true\n"
        f"bounds: {{xmin: {-(LANES - 1) * SLANT - 4 * SPACING - 3:.0f}, xmax: 22, "
        f"ymin: {-(LANES - 1) * SPACING - 3:.0f}, ymax: 3}}\n"
    )
    OUT.write_text(head + "\nboxes:\n" + "\n".join(boxes) + "\n\ncylinders:\n" + "\n".join(cylinders) + "\n")


if __name__ == "__main__":
    main()
