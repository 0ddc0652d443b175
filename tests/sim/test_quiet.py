"""``import_pybullet``: PyBullet's C banner kept off the terminal, the C library's stdio flushed
through the process's own symbols, or through the C library found by name where those lack it."""

from __future__ import annotations

import ctypes
import subprocess
import sys

import pytest

from fctl.sim import quiet


def test_the_first_import_prints_no_banner_and_runs_no_subprocess() -> None:
    code = "import sys; from fctl.sim.quiet import import_pybullet; import_pybullet(); print('subprocess' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "build time" not in done.stdout + done.stderr
    assert done.stdout.split() == ["False"]  # no ldconfig run to find the C library


def test_a_process_without_the_c_library_in_its_symbols_flushes_it_by_name(monkeypatch: pytest.MonkeyPatch) -> None:
    opened: list[str | None] = []
    real = ctypes.CDLL

    def cdll(name, *args, **kwargs):  # type: ignore[no-untyped-def]
        opened.append(name)
        if name is None:
            raise OSError("no symbols of its own")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(ctypes, "CDLL", cdll)
    quiet._flush_c_stdio()
    assert opened[0] is None and opened[1] is not None and "c" in opened[1]
