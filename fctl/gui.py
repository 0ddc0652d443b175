"""``fctl run --gui``: whether a display exists to watch a run in PyBullet's GUI."""

from __future__ import annotations

import os


def display_available() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
