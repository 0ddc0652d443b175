"""Headless Chromium for the tests of fctl's pages (view.html, the batch gallery).

CI installs Chromium (`.ci/run`): there a missing browser fails the test instead of skipping it,
so the page tests cannot pass by not running.
"""

from __future__ import annotations

import os
import shutil

import pytest

FLAGS = (
    "--headless",
    "--no-sandbox",  # root in a container: the sandbox cannot start
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
)


def chromium() -> str:
    """Chromium's path; fails under CI when it is missing, skips elsewhere."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    if os.environ.get("CI"):
        pytest.fail("chromium is not installed but CI is set (.ci/run installs it)")
    pytest.skip("chromium is not installed (Debian: apt-get install chromium)")
