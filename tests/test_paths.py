"""fctl.paths: finding data files by reference, refusing escapes."""

from __future__ import annotations

from pathlib import Path

import pytest

from fctl import paths
from fctl.errors import FctlError
from fctl.paths import data_root, resolve_reference

ROOT = Path(__file__).resolve().parents[1]


def test_data_root_is_the_project_root() -> None:
    root = data_root()
    assert root == ROOT
    assert (root / "worlds").is_dir() and (root / "robots").is_dir()


def test_data_root_follows_the_environment(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "worlds").mkdir()
    (tmp_path / "worlds" / "mine.yaml").write_text("name: mine\n")
    monkeypatch.setenv(paths.DATA_ENV, str(tmp_path))
    assert data_root() == tmp_path.resolve()
    assert (
        resolve_reference("mine", "worlds", None) == (tmp_path / "worlds" / "mine.yaml").resolve()
    )


def test_data_root_environment_must_be_a_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(paths.DATA_ENV, str(tmp_path / "missing"))
    with pytest.raises(FctlError, match="not a folder"):
        data_root()


@pytest.mark.parametrize(
    ("ref", "kind", "expected"),
    [
        ("wall", "worlds", "worlds/wall.yaml"),
        ("wall.yaml", "worlds", "worlds/wall.yaml"),
        ("diffdrive", "robots", "robots/diffdrive.yaml"),
        ("diffdrive_kinematic", "urdf", "robots/diffdrive_kinematic.urdf"),
        ("worlds/passage.yaml", "worlds", "worlds/passage.yaml"),
        ("./worlds/../worlds/empty.yaml", "worlds", "worlds/empty.yaml"),
    ],
    ids=["bare", "bare-with-suffix", "robot", "urdf", "relative-to-root", "dot-dot-inside"],
)
def test_references_without_a_base_resolve_in_the_data_root(
    ref: str, kind: str, expected: str
) -> None:
    assert resolve_reference(ref, kind, None) == ROOT / expected


def test_a_bare_name_is_looked_up_in_the_base_folder_first(tmp_path: Path) -> None:
    (tmp_path / "wall.yaml").write_text("name: my wall\n")
    assert resolve_reference("wall", "worlds", tmp_path) == (tmp_path / "wall.yaml").resolve()
    # ...and falls back to the data root's folder when the base folder has no such file
    assert resolve_reference("passage", "worlds", tmp_path) == ROOT / "worlds" / "passage.yaml"


def test_a_relative_path_is_resolved_against_the_base_folder(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "w.yaml").write_text("{}\n")
    assert (
        resolve_reference("sub/w.yaml", "worlds", tmp_path)
        == (tmp_path / "sub" / "w.yaml").resolve()
    )
    assert (
        resolve_reference("./sub/w", "worlds", tmp_path) == (tmp_path / "sub" / "w.yaml").resolve()
    )


@pytest.mark.parametrize(
    "ref",
    ["../../etc/passwd", "/etc/passwd", "../outside.yaml", "sub/../../outside.yaml"],
    ids=["dot-dot", "absolute", "parent", "down-and-up"],
)
def test_escapes_are_refused(ref: str, tmp_path: Path) -> None:
    base = tmp_path / "missions"
    (base / "sub").mkdir(parents=True)
    (tmp_path / "outside.yaml").write_text("{}\n")
    with pytest.raises(FctlError, match="path escapes the allowed folders"):
        resolve_reference(ref, "worlds", base)


def test_a_symlink_out_of_the_base_folder_is_refused(tmp_path: Path) -> None:
    base = tmp_path / "missions"
    base.mkdir()
    outside = tmp_path / "secret.yaml"
    outside.write_text("{}\n")
    (base / "inner.yaml").symlink_to(outside)
    with pytest.raises(FctlError, match="path escapes"):
        resolve_reference("inner", "worlds", base)


def test_an_absolute_path_inside_the_data_root_is_allowed(tmp_path: Path) -> None:
    path = ROOT / "robots" / "diffdrive.urdf"
    assert resolve_reference(str(path), "urdf", tmp_path) == path


def test_a_missing_file_suggests_the_closest_name() -> None:
    with pytest.raises(FctlError) as caught:
        resolve_reference("passge", "worlds", None)
    assert "no worlds file 'passge'" in str(caught.value)
    assert caught.value.hint == "did you mean passage?"


def test_the_suffix_must_fit_the_kind() -> None:
    with pytest.raises(FctlError, match="not a .yaml or .yml file"):
        resolve_reference("robots/diffdrive.urdf", "worlds", None)


def test_unknown_kinds_and_empty_references_are_refused() -> None:
    with pytest.raises(FctlError) as caught:
        resolve_reference("wall", "world", None)
    assert caught.value.hint == "did you mean worlds?"
    with pytest.raises(FctlError, match="empty"):
        resolve_reference("  ", "worlds", None)
