"""``fctl run --gui``: watch a mission in PyBullet's GUI, where a display exists."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from fctl.run import EXIT_USAGE


def display_available() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def run_gui(mission: Path, overrides: dict[str, str], speed: float) -> int:
    if not display_available():
        sys.stderr.write(
            "fctl run --gui: error: no display found (DISPLAY is not set); "
            "run without --gui, or use `fctl render RUN_DIR` for off-screen images\n"
        )
        return EXIT_USAGE
    from fctl.sim.gui import watch

    return watch(mission, overrides, speed)
