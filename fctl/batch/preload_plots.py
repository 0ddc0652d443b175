"""Imported by the local backend's fork server after ``fctl.batch.preload`` where a run of the
batch draws (thumbnails or full figures): fctl's plotting modules and matplotlib's first draw, so
that a run's figures cost only their own drawing. The figure drawn here lives in memory only (no
file, no thread) and is gone before the first fork; what fails is skipped, as in the preload.
"""

from __future__ import annotations

from fctl.batch.preload import freeze, import_each, quietly

MODULES = (
    "fctl.plot.draw",
    "fctl.plot.errors",
    "fctl.plot.modes",
    "fctl.plot.trajectory",
    "fctl.plot.thumbs",
)


def _preload() -> None:
    import_each(MODULES)
    try:
        from fctl.plot.thumbs import warm_up

        warm_up()  # matplotlib's first draw, in memory: a figure object, no file, no thread
    except Exception:  # noqa: BLE001, S110 - see fctl.batch.preload
        pass
    freeze()


quietly(_preload)
