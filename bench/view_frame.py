"""How long ``fctl view``'s page takes to redraw a frame of a 1000-robot run, in headless Chromium.

Prints the page's own self-test timing (median and maximum of its redraws at one cursor time,
trails, every robot and the picked robot's fans included). The bound a user feels is about
100 ms for a scrub to look immediate; this script reports, it does not assert.

    python bench/view_frame.py [--robots 1000] [--ticks 60] [--repeat 3]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE.parent / "tests" / "view"), str(HERE.parent / "tests")]

from test_view import selftest, write_run  # noqa: E402  (the test's run and browser driver)

from fctl.view import write_view  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=1000)
    ap.add_argument("--ticks", type=int, default=60)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    medians, maxima = [], []
    for i in range(args.repeat):
        with tempfile.TemporaryDirectory() as tmp:
            page = write_view(write_run(Path(tmp) / "big", args.robots, args.ticks))
            frame = selftest(page, "selftest=10", Path(tmp) / f"p{i}")["frame"]
        medians.append(frame["median_ms"])
        maxima.append(frame["max_ms"])
    print(f"view.html, {args.robots} robots x {args.ticks} ticks, {args.repeat} page loads:")
    print(f"  frame median of medians {statistics.median(medians):.1f} ms "
          f"(loads: {', '.join(f'{m:.1f}' for m in medians)}), worst frame {max(maxima):.1f} ms")


if __name__ == "__main__":
    main()
