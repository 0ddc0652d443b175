"""Every shipped mission, forced kinematic, on PyBullet and on the native 2-D backend in
lockstep: the same transitions? how far apart do the poses get, from which tick, and how far
apart were the two backends' ray hits before that (see tests/native_support.py)?

    PYTHONPATH=$PWD python bench/native_agreement.py [DURATION_S] [MISSION_SUBSTRING]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from native_support import MISSIONS, lockstep  # noqa: E402


def main() -> None:
    duration = float(sys.argv[1]) if len(sys.argv) > 1 else 60.0
    only = sys.argv[2] if len(sys.argv) > 2 else ""
    print(f"every shipped mission, dynamics kinematic, {duration:g} s on both backends")
    print("| mission | ticks | same transitions | max pose diff (m) | split tick | first ray diff tick "
          "| obstacle hit diff (m) | robot hit diff (m) | other body | wall (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for path in MISSIONS:
        if only not in str(path):
            continue
        start = time.perf_counter()
        try:
            a = lockstep(path, duration)
        except Exception as err:  # a mission that cannot run kinematic: say so and go on
            print(f"| {path.relative_to(MISSIONS[0].parents[2])} | error: {err} |")
            continue
        print(
            f"| {a.mission} | {a.ticks} | {'yes' if a.same_events else 'NO'} | {a.max_pose_diff:.3g} "
            f"| {a.split_tick if a.split_tick is not None else '-'} | {a.cause_tick if a.cause_tick is not None else '-'} "
            f"| {a.obstacle_error:.3g} | {a.robot_error:.3g} | {a.other_body} | {time.perf_counter() - start:.1f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
