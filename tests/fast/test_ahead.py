"""The twins built ahead of time (fctl.fast.ahead): every kernel Python calls is in the build, the
build is named by its source, a run on it never imports numba, and it computes the numpy path's
numbers bit for bit (the twins' own tests and every shipped mission, run on it)."""

from __future__ import annotations

import ast
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("numba")

from fctl.fast import ahead  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
FCTL = ROOT / "fctl"
TWIN_MODULES = ("numba_twins", "decide", "guards")
MISSION = ROOT / "missions" / "paper" / "fig7_switching.mission"
# What the suites run on the build skip anyway (test_kernel_agreement: 1000 robots in physics).
KNOWN_SKIP = "1000 robots in physics"


def _jitted(tree: ast.Module) -> dict[str, ast.FunctionDef]:
    return {
        node.name: node
        for node in tree.body
        if isinstance(node, ast.FunctionDef) and any(isinstance(d, ast.Name) and d.id == "jit" for d in node.decorator_list)
    }


def kernels_python_calls() -> set[str]:
    """``module.name`` of every jitted kernel Python code calls: the twins' own wrappers, and
    the rest of fctl as ``tw.X``, ``fast.twins.X``, ``guards.X`` or ``decide.X``."""
    called: set[str] = set()
    jitted: dict[str, dict[str, ast.FunctionDef]] = {}
    for module in TWIN_MODULES:
        tree = ast.parse((FCTL / "fast" / f"{module}.py").read_text())
        jitted[module] = _jitted(tree)
        for node in tree.body:
            if isinstance(node, ast.FunctionDef) and node.name not in jitted[module]:
                called |= {f"{module}.{n.id}" for n in ast.walk(node) if isinstance(n, ast.Name) and n.id in jitted[module]}
    spelled = {r"(?:\btw|fast\.twins)": "numba_twins", r"\bguards": "guards", r"\bdecide": "decide"}
    for path in FCTL.rglob("*.py"):
        if path.parent.name == "fast" and path.stem in TWIN_MODULES:
            continue
        text = path.read_text()
        for prefix, module in spelled.items():
            called |= {f"{module}.{name}" for name in re.findall(prefix + r"\.([A-Za-z_]\w*)", text) if name in jitted[module]}
    return called


def test_the_build_exports_every_kernel_python_calls_and_nothing_else() -> None:
    called = kernels_python_calls()
    assert "guards.choose" in called and "numba_twins._wrap_array" in called and "numba_twins._wrap" not in called
    assert set(ahead.SIGNATURES) == called


def test_each_signature_has_its_kernels_arguments() -> None:
    from numba.core.sigutils import normalize_signature

    # The kernels' parameters from their source: in a process that loaded a build, the modules'
    # kernels are the extension's functions, which have no Python signature to read.
    jitted = {module: _jitted(ast.parse((FCTL / "fast" / f"{module}.py").read_text())) for module in TWIN_MODULES}
    for entry, signature in ahead.SIGNATURES.items():
        module, name = entry.rsplit(".", 1)
        args, _ = normalize_signature(signature)
        assert len(args) == len(jitted[module][name].args.args), entry


def test_the_build_is_named_by_its_source(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    before = ahead.key()
    copy = tmp_path / "fctl"
    for name in ahead.SOURCES:
        (copy / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(FCTL / name, copy / name)
    monkeypatch.setattr(ahead, "ROOT", copy)
    monkeypatch.setattr(ahead, "_KEY", None)
    assert ahead.key() == before
    # A byte of a twin, or of a numba-free module whose constants a twin compiles in.
    for name, old, new in (
        ("fast/numba_twins.py", "TWO_PI = 2.0 * math.pi", "TWO_PI = math.pi * 2.0"),
        ("fast/layout.py", "FIRED, NEWS, BANDED = 1, 2, 4", "FIRED, NEWS, BANDED = 1, 2, 8"),
    ):
        text = (copy / name).read_text()
        assert old in text
        (copy / name).write_text(text.replace(old, new))
        monkeypatch.setattr(ahead, "_KEY", None)
        assert ahead.key() != before
        (copy / name).write_text(text)


def _fctl(*args: str, env: dict[str, str], cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "fctl", *args], env=env, capture_output=True, text=True, check=False, cwd=cwd)


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """An environment whose FCTL_CACHE_DIR holds this source's build, made by ``fctl twins build``."""
    if not any(shutil.which(cc) for cc in (os.environ.get("CC", "cc"), "gcc", "clang")):
        pytest.skip("no C compiler: numba's ahead-of-time compiler needs one")
    folder = tmp_path_factory.mktemp("cache")
    env = {**os.environ, "FCTL_CACHE_DIR": str(folder)}
    env.pop("FCTL_TWINS", None)
    done = _fctl("twins", "build", env=env)
    assert done.returncode == 0, done.stderr
    return env


def test_fctl_twins_build_writes_one_whole_file_and_status_names_it(cache: dict[str, str]) -> None:
    folder = Path(cache["FCTL_CACHE_DIR"]) / "twins"
    files = list(folder.iterdir())
    assert len(files) == 1 and files[0].name.startswith("fctl_twins_"), files  # no temporary left
    status = _fctl("twins", "status", env=cache)
    assert status.returncode == 0 and str(files[0]) in status.stdout
    again = _fctl("twins", "build", env=cache)  # there already: nothing rebuilt
    assert again.returncode == 0 and files[0].stat().st_mtime_ns == list(folder.iterdir())[0].stat().st_mtime_ns


RUN_ON_THE_BUILD = """
import json, sys
from pathlib import Path
from fctl import fast
from fctl.run import RunOptions, run_mission
out = run_mission(Path(sys.argv[1]), RunOptions(out_dir=Path(sys.argv[2]), plots=False, duration=float(sys.argv[3])))
assert out.kind == "ok", out.message
print(json.dumps({"form": fast.FORM, "path": fast.describe(), "numba": "numba" in sys.modules}))
"""


def _short_run(env: dict[str, str], out: Path) -> dict[str, object]:
    done = subprocess.run([sys.executable, "-c", RUN_ON_THE_BUILD, str(MISSION), str(out), "20"], env=env, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)  # type: ignore[no-any-return]


def test_a_short_run_on_auto_takes_the_build_without_importing_numba(cache: dict[str, str], tmp_path: Path) -> None:
    runs = {kernel: _short_run({**cache, "FCTL_KERNEL": kernel}, tmp_path / kernel) for kernel in ("auto", "numpy")}
    assert runs["auto"]["form"] == "ahead" and str(runs["auto"]["path"]).endswith("(built ahead of time)")
    assert runs["auto"]["numba"] is False and runs["numpy"]["numba"] is False
    for name in ("trajectory.csv", "events.jsonl"):
        assert (tmp_path / "auto" / name).read_bytes() == (tmp_path / "numpy" / name).read_bytes(), name


def test_the_twins_tests_and_every_shipped_mission_agree_on_the_build(cache: dict[str, str], tmp_path: Path) -> None:
    """The twins' own tests (each twin against its numpy original on awkward inputs, strided
    ones included), the compiled laws and guards, and test_kernel_agreement (every shipped
    mission, both dynamics, byte for byte against the numpy path), on the build: with
    FCTL_TWINS=ahead a process that could not load it fails instead of falling back."""
    import xml.etree.ElementTree as ET

    env = {**cache, "FCTL_TWINS": "ahead"}
    suites = ["tests/fast/test_twins.py", "tests/fast/test_decide.py", "tests/fast/test_kernel_agreement.py", "tests/automaton/test_compiled.py"]
    report = tmp_path / "report.xml"
    done = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider", f"--junitxml={report}", *suites],
        env=env, cwd=ROOT, capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stdout[-4000:]
    skips = [line for line in done.stdout.splitlines() if line.startswith("SKIPPED")]
    assert all(KNOWN_SKIP in line for line in skips), skips
    suite = ET.parse(report).getroot().find("testsuite")
    assert suite is not None
    ran = int(suite.get("tests", "0")) - int(suite.get("skipped", "0"))
    assert ran > 100 and suite.get("failures") == "0" and suite.get("errors") == "0"


def test_a_damaged_build_is_never_loaded(cache: dict[str, str], tmp_path: Path) -> None:
    folder = tmp_path / "twins"
    folder.mkdir()
    env = {**cache, "FCTL_CACHE_DIR": str(tmp_path)}
    name = Path(_fctl("twins", "status", env=cache).stdout.split()[4]).name
    (folder / name).write_bytes(b"\x7fELF not really")
    for twins, code in (("", 0), ("ahead", 2)):
        done = _fctl("run", str(MISSION), "--duration", "1", "--no-plots", "--quiet", "--out", str(tmp_path / f"run{twins}"), env={**env, "FCTL_KERNEL": "numba", "FCTL_TWINS": twins})
        assert done.returncode == code, done.stderr
        assert "Traceback" not in done.stderr
    assert "FCTL_TWINS=ahead, but the twins are not built" in done.stderr
    # auto: a short run that finds no usable build stays on numpy, numba's start-up unpaid
    short = _short_run({**env, "FCTL_KERNEL": "auto", "FCTL_TWINS": ""}, tmp_path / "short")
    assert short == {"form": "", "path": "numpy", "numba": False}


def test_a_build_that_cannot_be_written_is_one_clear_error(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("")
    done = _fctl("twins", "build", env={**os.environ, "FCTL_CACHE_DIR": str(blocker)})
    assert done.returncode == 1
    assert done.stderr.startswith("fctl twins build: error: cannot write the build to") and "Traceback" not in done.stderr


def test_a_bad_fctl_twins_is_a_usage_error(tmp_path: Path) -> None:
    done = _fctl("run", str(MISSION), "--duration", "1", "--no-plots", "--quiet", "--out", str(tmp_path / "run"), env={**os.environ, "FCTL_TWINS": "fortran"})
    assert done.returncode == 2 and "FCTL_TWINS='fortran': expected jit or ahead" in done.stderr
    assert not (tmp_path / "run").exists()
