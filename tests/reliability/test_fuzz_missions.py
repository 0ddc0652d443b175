"""Hostile and broken mission files: `fctl check` and `fctl run` end with exit 2 and a located
message, or (where the mutation still makes a valid mission) run normally; never a traceback
or a hang."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from swarm_support import runnable

from fctl.cli import main

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = runnable(sorted((ROOT / "missions").rglob("*.mission")))
SEED_TEXTS = [p.read_text() for p in SHIPPED] or ["parallel d0=0.8 until obstacle then serial d0=0.8\n"]
LOCATED = re.compile(r"^\S+:(\d+:\d+: error|.*: error): ", re.M)

TOKENS = ["then", "until", "->", "=", "(", ")", ",", "..", "over", "blend", "of", "nan", "inf",
          "-inf", "1e999", "-0", "9" * 400, "deg", "mode", "expect", "sweep", "\t", "\x00", "é", "#"]


def _run_cli(tmp_path: Path, data: bytes, command: str, capsys: pytest.CaptureFixture[str], short: bool = True) -> tuple[int, str]:
    path = tmp_path / "fuzz.mission"
    path.write_bytes(data)
    args = [command, str(path)]
    if command == "run":
        # Mutations that stay valid missions are run briefly; hostile inputs keep their own values.
        args += ["--duration", "0.5", "--dynamics", "kinematic"] if short else []
        args += ["--no-plots", "--quiet", "--out", str(tmp_path / "out")]
    try:
        code = main(args)
    except SystemExit as exc:  # argparse
        code = int(exc.code or 0)
    captured = capsys.readouterr()
    return code, captured.err


def _assert_clean(code: int, err: str) -> None:
    assert "Traceback" not in err
    assert code in (0, 1, 2), code
    if code == 2:
        assert LOCATED.search(err), err


mutation = st.tuples(
    st.sampled_from(range(len(SEED_TEXTS))),
    st.sampled_from(["truncate", "flip", "token", "dup_line", "long_line", "nest"]),
    st.integers(min_value=0, max_value=10_000),
    st.sampled_from(TOKENS),
)


def _mutate(seed: int, kind: str, pos: int, token: str) -> bytes:
    data = SEED_TEXTS[seed].encode()
    pos = pos % max(len(data), 1)
    if kind == "truncate":
        return data[:pos]
    if kind == "flip":
        return data[:pos] + bytes([data[pos] ^ (1 << (pos % 8))]) + data[pos + 1 :] if data else b"\xff"
    if kind == "token":
        return data[:pos] + f" {token} ".encode() + data[pos:]
    if kind == "dup_line":
        lines = data.splitlines(keepends=True)
        return b"".join(lines + lines[: pos % max(len(lines), 1)])
    if kind == "long_line":
        return data + b"serial d0=" + b"1" * 200_000 + b"\n"
    return data + b"mode deep: serial\ndeep -> deep when " + b"(" * 5000 + b"time >= 1s" + b")" * 5000 + b"\n"


@settings(max_examples=60, deadline=20_000, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mutation)
def test_mutated_missions_check_cleanly(tmp_path, capsys, m):
    code, err = _run_cli(tmp_path, _mutate(*m), "check", capsys)
    _assert_clean(code, err)


@settings(max_examples=25, deadline=60_000, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mutation)
def test_mutated_missions_run_cleanly(tmp_path, capsys, m):
    code, err = _run_cli(tmp_path, _mutate(*m), "run", capsys)
    _assert_clean(code, err)


@pytest.mark.parametrize(
    "data",
    [b"\xff\xfe\x00bad", b"serial d0=nan\n", b"serial d0=inf\n", b"serial k=1e999\n", b"duration -5s\n" + b"serial\n",
     b"world ../../etc/passwd\nserial\n", b"world /etc/passwd\nserial\n", b"robot ../../../etc/shadow\nserial\n",
     b"team 100000000\nserial\n", b"serial d0=0.8 " * 10000 + b"\n"],
    ids=["non-utf8", "nan", "inf", "huge", "negative-duration", "escape-world", "absolute-world", "escape-robot", "huge-team", "long-line"],
)
@pytest.mark.parametrize("command", ["check", "run"])
def test_hostile_inputs_are_refused_with_a_located_error(tmp_path, capsys, data, command):
    code, err = _run_cli(tmp_path, data, command, capsys, short=False)
    assert code == 2, err
    _assert_clean(code, err)
