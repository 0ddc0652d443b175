"""How big ``fctl view``'s page is and how long it takes to open and redraw a frame, in headless
Chromium, for teams of 1,000 and 10,000 robots (or the sizes given).

Per team size: the page's size, the frames it embeds (``fctl.view.page``: at most
MAX_ROBOT_FRAMES ticks x robots and MAX_FRAMES frames), the time to write it, and the page's
own self-test timing: from navigation to the first drawn frame (``load``), and the median and
worst of its redraws at 30 cursor times (trails, every robot and the picked robot's fans
included). The run is tests/view's synthetic one: robots on circles, so the outer robots move
hundreds of pixels a tick, the worst case for trails. The bound a user feels is about 100 ms
for a scrub to look immediate (the swarm issue asks 50 ms at 10,000 robots); this script
reports, it does not assert.

    python bench/view_frame.py [--robots 1000 10000] [--ticks 60] [--repeat 3] [--run DIR...]

``--run DIR`` measures the pages of real run folders instead (a mission's robots move a few
pixels a tick; ``fctl view`` writes the page into a temporary folder, the run is not touched).
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE.parent / "tests" / "view"), str(HERE.parent / "tests")]

from test_view import selftest, write_run  # noqa: E402  (the test's run and browser driver)

from fctl.view import write_view  # noqa: E402


def embedded_frames(page: Path) -> int:
    """How many frames the page's data block holds."""
    block = re.search(r'id="fctl-data">(.*?)</script>', page.read_text(), re.S)
    assert block, "no data block in the page"
    return len(json.loads(block.group(1))["t"])


def measure(robots: int, ticks: int, repeat: int, run_dir: Path | None = None) -> str:
    loads, medians, maxima = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        run = run_dir or write_run(Path(tmp) / "big", robots, ticks)
        start = time.perf_counter()
        page = write_view(run, Path(tmp) / "view.html")
        written = time.perf_counter() - start
        for i in range(repeat):
            report = selftest(page, "selftest=10", Path(tmp) / f"p{i}")
            loads.append(report["load_ms"])
            medians.append(report["frame"]["median_ms"])
            maxima.append(report["frame"]["max_ms"])
        size, frames = page.stat().st_size, embedded_frames(page)
        if run_dir is not None:
            data = json.loads(re.search(r'id="fctl-data">(.*?)</script>', page.read_text(), re.S).group(1))
            robots, ticks = len(data["robots"]), data["logged_ticks"]
    where = f"{run_dir}: " if run_dir is not None else ""
    return (
        f"{where}{robots} robots x {ticks} ticks: page {size / 1e6:.2f} MB, {frames} frames embedded, "
        f"written in {written:.2f} s; load {statistics.median(loads):.0f} ms, frame median of "
        f"medians {statistics.median(medians):.1f} ms (loads: {', '.join(f'{m:.1f}' for m in medians)}), "
        f"worst frame {max(maxima):.1f} ms"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, nargs="+", default=[1000, 10000])
    ap.add_argument("--ticks", type=int, default=60)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--run", type=Path, nargs="+", default=[], help="real run folders to measure instead")
    args = ap.parse_args()
    print(f"view.html, {args.repeat} page loads each:")
    for run_dir in args.run:
        print("  " + measure(0, 0, args.repeat, run_dir))
    for robots in [] if args.run else args.robots:
        print("  " + measure(robots, args.ticks, args.repeat))


if __name__ == "__main__":
    main()
