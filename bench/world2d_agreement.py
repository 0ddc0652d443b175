"""fctl.world2d's ray casts against PyBullet's, every shipped world: the table of
tests/world2d/test_ray_agreement.py at full size (see tests/world2d_support.py for what
grazing and the errors mean).

    PYTHONPATH=$PWD python bench/world2d_agreement.py [RAYS_PER_WORLD] [ROBOTS]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from world2d_support import EPS, PYBULLET_EPS, WORLDS, compare  # noqa: E402

KINDS = ("boxes, walls, robots", "cylinders", "polygons (meshes)")


def main() -> None:
    count = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
    robots = int(sys.argv[2]) if len(sys.argv) > 2 else 40
    print(f"{count} random horizontal rays per world, {robots} robots of every shipped profile; eps {EPS} m")
    print("| world | hits | grazing | disagree | explained | kind | hits compared | max error (m) | > 1e-6 m |")
    print("|---|---|---|---|---|---|---|---|---|")
    for world in WORLDS:
        o = compare(world, robots, count, seed=2026)
        for k, kind in enumerate(KINDS):
            err = o.error[o.kind == k]
            if not len(err):
                continue
            print(
                f"| {o.world} | {o.hits} | {o.grazing} | {len(o.disagree)} | {int(o.near.sum())} "
                f"| {kind} | {len(err)} | {err.max():.3g} | {int((err > EPS).sum())} |"
            )
    print(f"explained: disagreements grazing at PyBullet's convex-cast tolerance, {PYBULLET_EPS} m")


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
