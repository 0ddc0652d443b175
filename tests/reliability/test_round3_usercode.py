"""A mission's ``use`` under the stated trust model (docs/extending.md, "Trust"): paths kept in
the mission's folder tree, user code refused on request, every way an import can end besides
returning a located error, and a batch that reruns when any module of the user's code changes.

User code is written to temporary folders; each test forgets what it registered.
"""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from cli_support import Result, cli

import fctl
from fctl.errors import FctlError

pytestmark = pytest.mark.usefixtures("forget_user_code")

FCTL_ROOT = Path(fctl.__file__).resolve().parent

# A used file that leaves a mark when it runs: a refusal must leave none.
MARKING = "from pathlib import Path\nPath(__file__).with_name('ran').write_text('')\n"

# Two robots, kinematic, one second; the law line comes after.
BODY = "robot ideal\ndynamics kinematic\nteam 2 column spacing=0.8\nleader v=0 omega=0\nduration 1s\n"


def _mission(folder: Path, use: str, law: str = "serial", name: str = "m.mission") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(f"{use}\n{BODY}{law}\n")
    return path


def _process(*argv: object, cwd: Path, env: dict[str, str] | None = None, timeout: float = 120) -> Result:
    proc = subprocess.run(
        [sys.executable, "-m", "fctl", *map(str, argv)],
        cwd=cwd,
        env={**os.environ, **(env or {})},
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    return Result(proc.returncode, proc.stdout, proc.stderr)


# ---- paths stay inside the mission's folder tree -------------------------------------------


def _escape_by_symlink(tmp_path: Path) -> str:
    (tmp_path / "outside.py").write_text(MARKING)
    (tmp_path / "tree" / "laws").mkdir(parents=True)
    (tmp_path / "tree" / "laws" / "link.py").symlink_to(tmp_path / "outside.py")
    return "laws/link.py"


def _escape_by_dots(tmp_path: Path) -> str:
    (tmp_path / "outside.py").write_text(MARKING)
    return "../outside.py"


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda tmp: str(FCTL_ROOT / "__main__.py"), "an absolute path; a mission uses files of its own folder tree"),
        (lambda tmp: "~/laws.py", "an absolute path"),
        (_escape_by_dots, "outside.py is outside the mission's folder ("),
        (_escape_by_symlink, "outside.py is outside the mission's folder (through a symbolic link)"),
    ],
    ids=["absolute-into-fctl", "home", "dotdot", "symlink"],
)
def test_a_use_path_leaving_the_missions_folder_is_refused_located(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], make: object, message: str
) -> None:
    ref = make(tmp_path)  # type: ignore[operator]
    mission = _mission(tmp_path / "tree", f'use "{ref}"')
    result = cli(capsys, "check", mission)
    assert result.code == 2
    assert result.err.startswith(f"{mission}:1:1: error: use {ref!r}: "), result.err
    assert message in result.err
    assert "Traceback" not in result.err
    assert not (tmp_path / "ran").exists()


@pytest.mark.parametrize(
    ("folder", "ref", "what"),
    [
        (FCTL_ROOT.parent, "fctl/__main__.py", "fctl's installation"),
        (Path(pytest.__file__).resolve().parents[1], "pytest/__init__.py", "the Python installation"),
    ],
    ids=["fctl", "site-packages"],
)
def test_a_use_path_into_fctl_or_the_python_environment_is_refused(
    monkeypatch: pytest.MonkeyPatch, folder: Path, ref: str, what: str
) -> None:
    # Text without a file of its own resolves against the current folder: here one that holds
    # fctl's package, or the site-packages folder itself.
    monkeypatch.chdir(folder)
    with pytest.raises(FctlError) as caught:
        fctl.parse(f'use "{ref}"\nserial\n')
    text = str(caught.value)
    assert text.startswith(f"<mission>:1:1: error: use {ref!r}: the file {folder / ref} is part of {what}")
    assert "not the mission's own code" in text


@pytest.mark.parametrize(
    ("ref", "message"),
    [
        ("fctl.__main__", "a module of fctl itself, not user code"),
        ("fctl", "a module of fctl itself"),
        ("json.decoder", "a module of Python's standard library"),
    ],
)
def test_use_of_fctls_own_or_a_standard_module_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], ref: str, message: str
) -> None:
    mission = _mission(tmp_path, f"use {ref}")
    result = cli(capsys, "check", mission)
    assert result.code == 2
    assert result.err.startswith(f"{mission}:1:1: error: use {ref}: {message}")


# ---- refusing all user code ----------------------------------------------------------------


def _marked(tmp_path: Path) -> Path:
    (tmp_path / "laws").mkdir(parents=True, exist_ok=True)
    (tmp_path / "laws" / "mark.py").write_text(MARKING)
    return _mission(tmp_path, 'use "laws/mark.py"')


@pytest.mark.parametrize(
    "command",
    [["check"], ["fmt", "--check"], ["graph", "-o", "{tmp}/g.dot"]],
    ids=["check", "fmt-check", "graph"],
)
@pytest.mark.parametrize("how", ["flag", "env"])
def test_static_commands_refuse_user_code_on_request(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, command: list[str], how: str
) -> None:
    mission = _marked(tmp_path)
    argv = [c.replace("{tmp}", str(tmp_path)) for c in command]
    if how == "flag":
        argv.append("--no-user-code")
        reason = "--no-user-code refuses user code"
    else:
        monkeypatch.setenv("FCTL_NO_USER_CODE", "1")
        reason = "FCTL_NO_USER_CODE=1 refuses user code"
    result = cli(capsys, *argv, mission)
    assert result.code == 2
    assert result.err.startswith(f"{mission}:1:1: error: use 'laws/mark.py': this mission runs Python, and {reason}")
    assert not (tmp_path / "laws" / "ran").exists()
    assert not (tmp_path / "g.dot").exists()


def test_the_api_refuses_user_code_on_request(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    mission = _marked(tmp_path)
    expected = f"{mission}:1:1: error: use 'laws/mark.py': this mission runs Python, and user_code=False refuses"
    with pytest.raises(FctlError, match="user_code=False") as caught:
        fctl.parse(mission.read_text(), str(mission), user_code=False)
    assert str(caught.value).startswith(expected)
    with pytest.raises(FctlError) as caught:
        fctl.compile(mission, user_code=False)
    assert str(caught.value).startswith(expected)
    assert not (tmp_path / "laws" / "ran").exists()
    # The refusal ends with the call: the same mission then loads (and marks).
    fctl.parse(mission.read_text(), str(mission))
    assert (tmp_path / "laws" / "ran").exists()
    monkeypatch.setenv("FCTL_NO_USER_CODE", "perhaps")
    with pytest.raises(FctlError, match=r"FCTL_NO_USER_CODE=perhaps: expected 1 \(refuse user code\) or 0"):
        fctl.parse(mission.read_text(), str(mission))


# ---- sys.exit, KeyboardInterrupt, hangs at import ------------------------------------------


@pytest.mark.parametrize(
    ("command", "code"),
    [
        (["check"], 2),
        (["fmt", "--check"], 2),
        (["graph", "-o", "{tmp}/g.dot"], 2),
        (["run", "--no-plots", "--quiet", "--out", "{tmp}/run"], 2),
        (["test", "--out", "{tmp}/test"], 1),
        (["batch", "--seeds", "2", "--no-plots", "--out", "{tmp}/batch"], 1),
    ],
    ids=["check", "fmt", "graph", "run", "test", "batch"],
)
def test_a_used_file_calling_sys_exit_0_at_import_fails_the_command(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: list[str], code: int
) -> None:
    (tmp_path / "laws").mkdir()
    (tmp_path / "laws" / "quits.py").write_text("import sys\n\nsys.exit(0)\n")
    mission = _mission(tmp_path, 'use "laws/quits.py"')
    result = cli(capsys, *[c.replace("{tmp}", str(tmp_path)) for c in command], mission)
    assert result.code == code
    said = result.out + result.err
    assert "quits.py called sys.exit(0) while being imported" in said
    if code == 2:
        assert result.err.startswith(f"{mission}:1:1: error: quits.py called sys.exit(0)")
    assert f'File "{tmp_path / "laws" / "quits.py"}", line 3, in <module>' in said


def test_keyboard_interrupt_raised_at_import_is_an_error_while_ctrl_c_still_interrupts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "laws").mkdir()
    (tmp_path / "laws" / "ki.py").write_text("raise KeyboardInterrupt\n")
    mission = _mission(tmp_path, 'use "laws/ki.py"')
    result = cli(capsys, "check", mission)
    assert result.code == 2
    assert result.err.startswith(f"{mission}:1:1: error: ki.py raised KeyboardInterrupt while being imported")
    # A Ctrl-C that lands while a used file sleeps at import stops the command as interrupted.
    (tmp_path / "laws" / "slow.py").write_text(MARKING + "import time\ntime.sleep(60)\n")
    slow = _mission(tmp_path, 'use "laws/slow.py"', name="slow.mission")
    proc = subprocess.Popen(
        [sys.executable, "-m", "fctl", "check", str(slow)],
        cwd=tmp_path,
        env={**os.environ, "FCTL_USE_TIMEOUT": "0"},
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 60
        while not (tmp_path / "laws" / "ran").exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert (proc.returncode, err.strip()) == (1, "fctl: interrupted")


@pytest.mark.parametrize(
    "body",
    ["while True:\n    pass\n", "import time\ntime.sleep(600)\n"],
    ids=["busy-loop", "sleep"],
)
def test_a_hanging_import_is_cut_by_the_time_limit(tmp_path: Path, body: str) -> None:
    (tmp_path / "laws").mkdir()
    (tmp_path / "laws" / "hangs.py").write_text(body)
    mission = _mission(tmp_path, 'use "laws/hangs.py"')
    start = time.monotonic()
    result = _process("check", mission, cwd=tmp_path, env={"FCTL_USE_TIMEOUT": "1"}, timeout=60)
    assert time.monotonic() - start < 30
    assert result.code == 2
    assert result.err.startswith(f"{mission}:1:1: error: hangs.py did not finish importing within 1 s")
    assert "FCTL_USE_TIMEOUT=SECONDS" in result.err


def test_a_bad_time_limit_is_refused_by_name(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    mission = _marked(tmp_path)
    monkeypatch.setenv("FCTL_USE_TIMEOUT", "soon")
    result = cli(capsys, "check", mission)
    assert result.code == 2
    assert "FCTL_USE_TIMEOUT=soon: expected a number of seconds" in result.err
    assert not (tmp_path / "laws" / "ran").exists()


# ---- a batch's reuse covers every module of user code --------------------------------------

# laws/konst.py drives every robot straight at laws/gains.py's V, importing it by folder.
KONST = """\
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import gains  # noqa: E402

from fctl.registry import register_law  # noqa: E402


@register_law("konst", slot="serial", doc="drive straight at gains.V")
def konst(x, p):
    return np.full(x.d.shape, gains.V), np.zeros(x.d.shape)
"""

# The same as a package, used as `use lab7.laws`: lab7/laws.py imports lab7/gains.py.
LAB_LAWS = KONST.replace("import gains  # noqa: E402", "from lab7 import gains  # noqa: E402").replace(
    '"konst"', '"labkonst"'
)


def _user_project(tmp_path: Path) -> list[Path]:
    (tmp_path / "laws").mkdir()
    (tmp_path / "laws" / "konst.py").write_text(KONST)
    (tmp_path / "laws" / "gains.py").write_text("V = 0.1\n")
    (tmp_path / "lab7").mkdir()
    (tmp_path / "lab7" / "__init__.py").write_text("")
    (tmp_path / "lab7" / "laws.py").write_text(LAB_LAWS)
    (tmp_path / "lab7" / "gains.py").write_text("V = 0.1\n")
    return [
        _mission(tmp_path, 'use "laws/konst.py"', "konst", name="a.mission"),
        _mission(tmp_path, "use lab7.laws", "labkonst", name="b.mission"),
    ]


def _batch(tmp_path: Path, missions: list[Path]) -> tuple[dict[str, str], dict[str, float]]:
    """Each run's attempts (0: reused) and its follower's last x."""
    env = {"PYTHONPATH": os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])}
    result = _process("batch", *missions, "--seeds", "1", "--no-plots", "--out", tmp_path / "b", cwd=tmp_path, env=env)
    assert result.code == 0, result.err
    with (tmp_path / "b" / "results.csv").open(newline="") as fh:
        attempts = {row["mission"]: row["attempts"] for row in csv.DictReader(fh)}
    last_x = {}
    for name in ("a", "b"):
        with (tmp_path / "b" / name / "seed=0" / "trajectory.csv").open(newline="") as fh:
            last_x[name] = float([r for r in csv.DictReader(fh) if r["robot"] == "2"][-1]["x"])
    return attempts, last_x


def test_a_batch_reruns_when_a_module_a_used_law_imports_changes(tmp_path: Path) -> None:
    missions = _user_project(tmp_path)
    attempts, first = _batch(tmp_path, missions)
    assert set(attempts.values()) == {"1"}
    attempts, again = _batch(tmp_path, missions)
    assert set(attempts.values()) == {"0"} and again == first  # nothing changed: both reused
    (tmp_path / "laws" / "gains.py").write_text("V = 0.2\n")
    (tmp_path / "lab7" / "gains.py").write_text("V = 0.3\n")
    attempts, edited = _batch(tmp_path, missions)
    assert set(attempts.values()) == {"1"}  # both redone, with the edited speeds
    assert edited["a"] - first["a"] == pytest.approx(0.1, abs=1e-9)
    assert edited["b"] - first["b"] == pytest.approx(0.2, abs=1e-9)


def test_a_law_reloads_in_one_process_when_a_module_it_imports_changes(tmp_path: Path) -> None:
    mission = _user_project(tmp_path)[0]
    try:
        first = fctl.compile(mission)
        (tmp_path / "laws" / "gains.py").write_text("V = 0.25\n")
        second = fctl.compile(mission)
        gains = str((tmp_path / "laws" / "gains.py").resolve())
        assert first.user_code[gains] != second.user_code[gains]
        assert sys.modules["gains"].V == 0.25  # what the recorded hash says is what runs
    finally:
        sys.path.remove(str(tmp_path / "laws"))
        sys.modules.pop("gains", None)
