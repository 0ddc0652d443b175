"""``fctl view``: one self-contained ``view.html`` to watch a run in a browser.

The page opens from disk with no server and no network: its script, style and the run's data
are inline. The data is embedded compactly: each per-robot column of trajectory.csv is a
little-endian float32 (or uint8) array over ticks x robots, base64-encoded in one JSON block,
so a 1000-robot run costs about 4 bytes per number instead of the CSV's ~10.

The page draws the world (obstacles, bounds), every robot as a heading triangle filled with
its mode's colour and outlined in its own, fading trails, and the picked robot's sensor fans,
on axes with tick labels in metres, each robot labelled with its id (a big team: its leaders
and the picked robot). The view holds every pose and every robot's fans over the whole run
(``fctl.view.bounds``). A timeline scrubs, play/pause and a speed menu animate, and a robot
picker (menu or click) shows d, beta, gamma, mode and its last switch at the cursor time.

Nothing from a run becomes markup or script: values reach the page only through
``fctl.view.escape`` (HTML text, or JSON in a script element, filled in one pass), and the
script puts names on the page with ``textContent``.

``view.html#selftest=T1,T2`` makes the page report, in ``<pre id="selftest">``, the positions
it drew at each cursor time and its frame time (what the headless-Chromium test reads).

Typical use::

    write_view("runs/fig7")              # runs/fig7/view.html
"""

from __future__ import annotations

from fctl.view.page import view_data, write_view

__all__ = ["view_data", "write_view"]
