"""A progress bar on stderr for runs that take more than a couple of seconds on a terminal."""

from __future__ import annotations

import sys
import time
from typing import TextIO

SHOW_AFTER = 2.0  # s: short runs finish before a bar would be useful
REDRAW_EVERY = 0.2  # s


def eta_text(elapsed: float, frac: float) -> str:
    """``eta 12.3s``, or ``eta --`` while nothing is done (no rate to extrapolate from yet)."""
    if frac <= 0.0:
        return f"eta {'--':>6} "
    return f"eta {elapsed * (1.0 - frac) / frac:6.1f}s"


class ProgressBar:
    def __init__(self, label: str, stream: TextIO | None = None, enabled: bool | None = None) -> None:
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.label = label
        self.start = time.monotonic()
        self.last = 0.0
        self.shown = False

    def __call__(self, done: float, total: float) -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        elapsed = now - self.start
        if elapsed < SHOW_AFTER or now - self.last < REDRAW_EVERY:
            return
        self.last = now
        frac = min(max(done / total, 0.0), 1.0) if total > 0 else 1.0
        width = 30
        bar = "#" * int(frac * width) + "-" * (width - int(frac * width))
        self.stream.write(f"\r{self.label} [{bar}] {frac * 100:5.1f}%  {eta_text(elapsed, frac)}")
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            self.shown = False  # closed once: a second close adds no empty line
            self.stream.write("\n")
            self.stream.flush()
