"""fctl.paths: finding data files by reference, refusing escapes, reading YAML under limits."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from fctl import paths
from fctl.errors import ConfigError, FctlError
from fctl.paths import data_root, load_yaml, resolve_reference
from fctl.scenario.yamlcheck import check_keys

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


# ---- load_yaml ----


def test_invalid_yaml_is_located(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("name: x\nwalls: [\n  {start: [0, 0]\n")
    with pytest.raises(ConfigError) as caught:
        load_yaml(path)
    text = str(caught.value)
    assert text.startswith(str(path)) and "invalid YAML at line" in text and "column" in text


def test_an_alias_bomb_is_refused_quickly(tmp_path: Path) -> None:
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 10):
        prev = f"*a{i - 1}"
        lines.append(f"a{i}: &a{i} [{', '.join([prev] * 10)}]")  # 10^10 nodes when expanded
    path = tmp_path / "bomb.yaml"
    path.write_text("\n".join(lines) + "\n")
    start = time.perf_counter()
    with pytest.raises(ConfigError, match="more than .* nodes"):
        load_yaml(path)
    assert time.perf_counter() - start < 5.0


def test_a_recursive_alias_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "loop.yaml"
    path.write_text("a: &a [*a]\n")
    with pytest.raises(ConfigError):
        load_yaml(path)


def test_deep_nesting_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "deep.yaml"
    path.write_text("a: " + "[" * 200 + "]" * 200 + "\n")
    with pytest.raises(ConfigError, match="nested deeper"):
        load_yaml(path)


def test_large_files_are_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(paths, "MAX_YAML_BYTES", 64)
    path = tmp_path / "big.yaml"
    path.write_text("name: " + "x" * 100 + "\n")
    with pytest.raises(ConfigError, match="larger than 64 bytes"):
        load_yaml(path)


def test_unreadable_and_binary_files_are_reported(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="cannot read"):
        load_yaml(tmp_path / "absent.yaml")
    path = tmp_path / "binary.yaml"
    path.write_bytes(b"name: \xff\xfe\n")
    with pytest.raises(ConfigError, match="not UTF-8"):
        load_yaml(path)


def test_check_keys_names_the_key_path_and_the_closest_key() -> None:
    with pytest.raises(ConfigError) as caught:
        check_keys({"thicknes": 1}, ("start", "end", "thickness"), path="w.yaml", key="walls[2]")
    error = caught.value
    assert error.key == "walls[2].thicknes" and error.hint == "did you mean thickness?"
    assert str(error).startswith("w.yaml: walls[2].thicknes: error: unknown key")


def test_load_yaml_parses_a_file_once_per_content_and_hands_out_copies(tmp_path: Path) -> None:
    from fctl.paths import load_yaml

    path = tmp_path / "w.yaml"
    path.write_text("boxes:\n  - {center: [1, 2]}\n")
    first = load_yaml(path)
    first["boxes"].append("mutated by a caller")
    assert load_yaml(path) == {"boxes": [{"center": [1, 2]}]}
    path.write_text("boxes: []\n")
    assert load_yaml(path) == {"boxes": []}
