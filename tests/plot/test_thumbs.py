"""Gallery thumbnails: the full figures' data without their text, at thumbnail size."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.collections import LineCollection
from PIL import Image
from run_dirs import SWITCH, pixel_size

from fctl.errors import ParameterError
from fctl.plot import load_run, plot_errors, plot_trajectory
from fctl.plot.kinds import GALLERY_FIGURES, plot_mode, thumbnail_name
from fctl.plot.thumbs import THUMB_DPI, THUMB_SIZE, draw_thumbnails, thumbnail_figures, warm_up
from fctl.results.record import DERIVED_FILES


def test_thumbnails_are_small_pngs_beside_the_data(run_dir: Path) -> None:
    written = draw_thumbnails(run_dir)
    assert set(written) == set(GALLERY_FIGURES) == {"trajectory", "errors"}
    for name, path in written.items():
        assert path == run_dir / f"{name}.thumb.png" == run_dir / thumbnail_name(name)
        with Image.open(path) as im:
            assert im.format == "PNG" and im.size == pixel_size(THUMB_SIZE, THUMB_DPI)
            # Drawn, not blank: the paths and bands put many colours on the white canvas.
            assert len(im.convert("RGB").getcolors(maxcolors=1 << 16) or ()) > 20
    # No full-size figure was drawn: those are deferred to fctl plot.
    assert not any((run_dir / f"{n}.png").exists() for n in ("trajectory", "errors", "modes"))


def test_thumbnails_keep_the_data_and_drop_the_text(run_dir: Path) -> None:
    run = load_run(run_dir)
    thumbs = thumbnail_figures(run_dir)
    full = {"trajectory": plot_trajectory(run), "errors": plot_errors(run)}
    for name, fig in thumbs.items():
        assert not fig.legends and fig.get_layout_engine() is None
        assert len(fig.axes) == len(full[name].axes)
        for ax, ref in zip(fig.axes, full[name].axes, strict=True):
            assert ax.get_title() == ax.get_xlabel() == ax.get_ylabel() == ""
            assert list(ax.get_xticks()) == [] and list(ax.get_yticks()) == []
            # The same lines, point for point, and the same collections (bands, robots, switches).
            assert len(ax.get_lines()) == len(ref.get_lines())
            for line, ref_line in zip(ax.get_lines(), ref.get_lines(), strict=True):
                np.testing.assert_array_equal(line.get_xydata(), ref_line.get_xydata())
            assert [type(c) for c in ax.collections] == [type(c) for c in ref.collections]
    # The error panels still mark each switch.
    for ax in thumbs["errors"].axes:
        (switches,) = [c for c in ax.collections if isinstance(c, LineCollection)]
        assert sorted(seg[0][0] for seg in switches.get_segments()) == sorted(SWITCH.values())
    # Stacked top to bottom without overlapping, inside the canvas.
    boxes = [ax.get_position() for ax in thumbs["errors"].axes]
    assert all(0 <= b.y0 < b.y1 <= 1 and 0 <= b.x0 < b.x1 <= 1 for b in boxes)
    assert all(upper.y0 > lower.y1 for upper, lower in zip(boxes, boxes[1:], strict=False))


def test_a_new_run_removes_old_thumbnails() -> None:
    # fctl.results.record.clear_outputs removes DERIVED_FILES: stale thumbnails must not survive a rerun.
    assert {thumbnail_name(n) for n in GALLERY_FIGURES} <= set(DERIVED_FILES)


def test_warm_up_writes_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    warm_up()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("value", "mode"),
    [(True, "full"), (False, "none"), ("thumbs", "thumbs"), ("full", "full"), ("none", "none")],
)
def test_plot_mode(value: bool | str, mode: str) -> None:
    assert plot_mode(value) == mode


def test_unknown_plot_mode_is_refused() -> None:
    with pytest.raises(ParameterError, match="unknown plot mode 'thumb'; choose from thumbs"):
        plot_mode("thumb")
