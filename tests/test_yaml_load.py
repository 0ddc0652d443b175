"""fctl.yaml_load: YAML files read under limits on size, nodes and depth, each parse located."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from fctl import yaml_load
from fctl.errors import ConfigError
from fctl.yaml_load import load_yaml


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
    monkeypatch.setattr(yaml_load, "MAX_YAML_BYTES", 64)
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


def test_load_yaml_parses_a_file_once_per_content_and_hands_out_copies(tmp_path: Path) -> None:
    path = tmp_path / "w.yaml"
    path.write_text("boxes:\n  - {center: [1, 2]}\n")
    first = load_yaml(path)
    first["boxes"].append("mutated by a caller")
    assert load_yaml(path) == {"boxes": [{"center": [1, 2]}]}
    path.write_text("boxes: []\n")
    assert load_yaml(path) == {"boxes": []}
