"""``use``: a mission loads the user code that registers its laws and events.

``use "laws/pursuit.py"`` runs a Python file of the mission's own folder tree (``resolve_use``:
no absolute path, nothing outside that tree, in fctl or in the Python environment); ``use
pkg.mod`` imports an installed module that is neither fctl's nor the standard library's, or
loads the entry point of that name in the group ``fctl.plugins`` (calling it when it is a
function). What the code registers (``fctl.registry.register_law`` / ``register_event``) then
works like a built-in in every command, in whichever process compiles the mission (batch
workers, Ray included). A mission with ``use`` is code: every command that reads it, the static
ones (check, fmt, graph, ``fctl.parse``) included, runs that code unless user code is refused
(``refuse_user_code``, ``--no-user-code``, ``FCTL_NO_USER_CODE=1``).

A file is run once per process and content: using it again (two missions of one
``fctl test``, every run of a batch worker) finds it loaded. A file that fails, exits, raises
``KeyboardInterrupt`` or hangs past the time limit (``fctl.dsl.userimport``) is a
``UserCodeError`` at the ``use`` statement with the user's own traceback.

The mission's sha256 (``mission_sha256``) covers the text of every file it uses, so a batch
reruns when a law's code changes; a mission without ``use`` keeps the sha256 of its text. The
user's modules those files import are a run's inputs (``user_code_inputs``), with their hashes.

Typical use::

    uses = use_statements(text, "m.mission")     # the use statements alone, with their spans
    load_uses(uses, text, Path("missions"))
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.machinery
import importlib.util
import os
import re
import sys
import sysconfig
from collections.abc import Iterable, Iterator, Sequence
from contextlib import AbstractContextManager, contextmanager, nullcontext
from contextvars import ContextVar
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path
from types import ModuleType

from fctl import provenance
from fctl.dsl import ast
from fctl.dsl.userimport import FCTL_DIR, ImportFailed, run_import
from fctl.errors import FctlError, SourceError, Span

ENTRY_POINT_GROUP = "fctl.plugins"
NO_USER_CODE_ENV = "FCTL_NO_USER_CODE"
_TRUE = ("1", "true", "yes", "on")
_FALSE = ("", "0", "false", "no", "off")
# Set inside ``refuse_user_code`` (the --no-user-code of a static command, or the API's
# user_code=False): a context variable, so that it ends with the call that set it.
_REFUSED: ContextVar[str | None] = ContextVar("fctl_user_code_refused", default=None)
_USE_LINE = re.compile(r"[ \t]*use\b")
# Module names given to users' files: one per resolved path, so that two files called
# laws.py in two folders stay apart.
_MODULE_PREFIX = "fctl_use_"


class UserCodeError(SourceError):
    """User code named by ``use`` could not be loaded; shows the user's traceback."""

    def __init__(
        self,
        message: str,
        span: Span,
        *,
        detail: str = "",
        hint: str | None = None,
        source_line: str | None = None,
    ) -> None:
        super().__init__(message, span, hint=hint, source_line=source_line)
        self.detail = detail

    def __str__(self) -> str:
        text = super().__str__()
        return text + "\n" + self.detail.rstrip() if self.detail else text


@dataclass(frozen=True)
class _Loaded:
    sha256: str
    module: str
    # The user's files its import brought in besides itself, with their sha256 then.
    imports: tuple[tuple[Path, str], ...] = ()


# What this process has loaded: resolved path (or a module's name) -> content digest, module
# name and imports. A registry is process-wide by nature (like sys.modules), and so is the
# record of what filled it.
_LOADED: dict[Path, _Loaded] = {}
_MODULES: dict[str, tuple[tuple[Path, str], ...]] = {}


@contextmanager
def refuse_user_code(reason: str = "user code is refused") -> Iterator[None]:
    """Inside, a mission's ``use`` is an error at its line instead of running any Python."""
    token = _REFUSED.set(reason)
    try:
        yield
    finally:
        _REFUSED.reset(token)


def user_code_policy(allowed: bool, reason: str = "user_code=False refuses user code") -> AbstractContextManager[None]:
    """``refuse_user_code(reason)`` unless ``allowed`` (then user code runs as the environment says)."""
    return nullcontext() if allowed else refuse_user_code(reason)


def user_code_refusal() -> str | None:
    """Why user code may not run now (``refuse_user_code`` or ``FCTL_NO_USER_CODE``), or None."""
    reason = _REFUSED.get()
    if reason is not None:
        return reason
    value = os.environ.get(NO_USER_CODE_ENV, "").strip().lower()
    if value in _TRUE:
        return f"{NO_USER_CODE_ENV}={os.environ[NO_USER_CODE_ENV]} refuses user code"
    if value not in _FALSE:
        raise FctlError(f"{NO_USER_CODE_ENV}={os.environ[NO_USER_CODE_ENV]}: expected 1 (refuse user code) or 0")
    return None


def use_statements(text: str, path: str) -> list[ast.UseStmt]:
    """The ``use`` statements of a mission, parsed alone (every other line blanked).

    Empty when the text has none or when a ``use`` line is malformed: the full parse that
    follows reports that with every other syntax error.
    """
    lines = text.split("\n")
    if not any(_USE_LINE.match(line) for line in lines):
        return []
    masked = "\n".join(line if _USE_LINE.match(line) else "" for line in lines)
    from fctl.dsl.parse import parse_tree

    try:
        mission = parse_tree(masked, path)
    except FctlError:
        return []
    return [s for s in mission.statements if isinstance(s, ast.UseStmt)]


def load_uses(uses: Sequence[ast.UseStmt], text: str, base_dir: Path | None) -> None:
    """Load every ``use`` in order; the first failure (or refusal) raises a UserCodeError."""
    lines = text.split("\n")
    for stmt in uses:
        line = lines[stmt.span.line - 1] if 1 <= stmt.span.line <= len(lines) else None
        try:
            refusal = user_code_refusal()
            if refusal is not None:
                raise ImportFailed(
                    f"use {stmt.ref!r}: this mission runs Python, and {refusal}",
                    hint="a mission with `use` is code, to allow only for a mission you trust like a script",
                )
            if stmt.kind == "file":
                path = resolve_use(stmt.ref, base_dir)
                load_file(path)
                _check_grammar(path)
            else:
                load_module(stmt.ref)
                _check_grammar(None)
        except UserCodeError:
            raise
        except ImportFailed as failed:
            raise UserCodeError(
                failed.message, stmt.span, detail=failed.detail, hint=failed.hint, source_line=line
            ) from None
        except FctlError as err:
            raise UserCodeError(
                f"use {stmt.ref!r}: {err.message}", stmt.span, hint=err.hint, source_line=line
            ) from None


def _check_grammar(path: Path | None) -> None:
    """The mission grammar with the events just registered; a conflict undoes a file's load.

    An event whose syntax the grammar cannot take (two events written alike) would break every
    later parse in this process, so the file's events are unregistered before the error.
    """
    from fctl.dsl.parse import reserved_words

    try:
        reserved_words()  # builds the grammar for the events registered now
    except FctlError as err:
        if path is not None:
            _forget(path.resolve())
        raise ImportFailed(err.message, hint=err.hint) from None


def _forget(path: Path) -> None:
    from fctl.registry.drives import all_drives, unregister_drive
    from fctl.registry.events import all_events, unregister_event
    from fctl.registry.laws import all_laws, unregister_law
    from fctl.registry.sensors import all_sensors, unregister_sensor

    for name, law in all_laws().items():
        if law.origin == str(path):
            unregister_law(name)
    for name, ev in all_events().items():
        if ev.origin == str(path):
            unregister_event(name)
    for name, drive in all_drives().items():
        if drive.origin == str(path):
            unregister_drive(name)
    for name, sensor in all_sensors().items():
        if sensor.origin == str(path):
            unregister_sensor(name)
    loaded = _LOADED.pop(path, None)
    if loaded is not None:
        sys.modules.pop(loaded.module, None)


def resolve_use(ref: str, base_dir: Path | None) -> Path:
    """The Python file ``use "ref"`` names: a relative path inside the mission's folder tree.

    The tree is ``base_dir`` (the mission's folder; the current folder for text without one).
    Refused, as ``FctlError``: an absolute or ``~`` path, a path whose real file (``..`` folded,
    symlinks followed) lies outside the tree, and one inside fctl or the Python environment
    (``sys.prefix``, the standard library, site-packages) even when the tree holds them.
    """
    tree = (base_dir if base_dir is not None else Path.cwd()).resolve()
    if not ref.strip() or "\0" in ref:
        raise FctlError("not a file name")
    stay = f"write a path relative to the mission's folder {tree}, which it may not leave"
    if Path(ref).is_absolute() or ref.startswith(("~", "/", "\\")):
        raise FctlError("an absolute path; a mission uses files of its own folder tree", hint=stay)
    given = tree / (ref if Path(ref).suffix else ref + ".py")
    if given.suffix != ".py":
        raise FctlError("not a .py file")
    resolved = given.resolve()
    if not resolved.is_relative_to(tree):
        via = " (through a symbolic link)" if _lexically_inside(given, tree) else ""
        raise FctlError(f"the file {resolved} is outside the mission's folder{via}", hint=stay)
    for protected, what in _protected_folders():
        if resolved.is_relative_to(protected):
            raise FctlError(
                f"the file {resolved} is part of {what}, not the mission's own code",
                hint="a mission uses its own files; an installed package is written without quotes: use pkg.mod",
            )
    if not resolved.is_file():
        raise FctlError(f"no such file (looked for {resolved})", hint=_closest(given))
    return resolved


def _lexically_inside(path: Path, tree: Path) -> bool:
    return Path(os.path.normpath(path)).is_relative_to(tree)


def _closest(path: Path) -> str | None:
    from fctl.errors import did_you_mean

    folder = path.parent
    names = [p.stem for p in folder.glob("*.py")] if folder.is_dir() else []
    return did_you_mean(path.stem, names)


def _protected_folders() -> list[tuple[Path, str]]:
    """Folders whose files are never a mission's own: fctl, the interpreter's environment."""
    out = [(FCTL_DIR, "fctl's installation")]
    paths = sysconfig.get_paths()
    for key in ("stdlib", "platstdlib", "purelib", "platlib"):
        if paths.get(key):
            out.append((Path(paths[key]).resolve(), "the Python installation"))
    if sys.prefix != sys.base_prefix:  # a virtual environment: all of it
        out.append((Path(sys.prefix).resolve(), "the virtual environment"))
    return out


def load_file(path: Path) -> None:
    """Run a user's file once per content; raises ImportFailed with its traceback."""
    path = path.resolve()
    data = path.read_bytes()
    digest = hashlib.sha256(data).hexdigest()
    known = _LOADED.get(path)
    if known is not None:
        if known.sha256 == digest and _unchanged(known.imports):
            return
        _drop(known.imports)
    name = _MODULE_PREFIX + hashlib.sha256(str(path).encode()).hexdigest()[:12] + "_" + _ident(path.stem)
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:  # pragma: no cover - a .py path always has one
        raise ImportFailed(f"cannot load {path} as Python")
    loader = spec.loader
    module = importlib.util.module_from_spec(spec)
    # In sys.modules while it runs, so that registrations can name their file and pickling
    # (dataclasses, Ray) finds the module.
    sys.modules[name] = module
    try:
        imports = run_import(path.name, lambda: loader.exec_module(module), root=name)
    except BaseException:
        del sys.modules[name]
        raise
    _LOADED[path] = _Loaded(digest, name, imports)


def _unchanged(imports: Iterable[tuple[Path, str]]) -> bool:
    return all(provenance.file_sha256(path) == digest for path, digest in imports)


def _drop(imports: Iterable[tuple[Path, str]]) -> None:
    """Forget the modules of these files, so that loading the user code again imports them
    afresh: after an edit, what a run records as its inputs is what it ran."""
    files = {path for path, _ in imports}
    for name, module in list(sys.modules.items()):
        file = getattr(module, "__file__", None)
        if isinstance(file, str) and Path(file).resolve() in files:
            del sys.modules[name]


def load_module(ref: str) -> None:
    """Import ``ref`` (a module, or an entry point of ``fctl.plugins``); raises ImportFailed.

    An entry point is an installed distribution's declaration for fctl, and runs. A plain
    module must not be fctl's own (``use fctl.__main__`` would run fctl inside itself) nor the
    standard library's (which registers nothing); anything else on ``sys.path`` is imported.
    """
    known = _MODULES.get(ref)
    if known is not None:
        if _unchanged(known):
            return
        _drop(known)
    points = [ep for ep in entry_points(group=ENTRY_POINT_GROUP) if ep.name == ref]
    if points:
        point = points[0]

        def call_point() -> None:
            obj = point.load()
            if callable(obj) and not isinstance(obj, ModuleType):
                obj()

        top = point.module.split(".")[0]
        _MODULES[ref] = run_import(ref, call_point, root=point.module, package=top, verb="import", own=True)
        return
    top = ref.split(".")[0]
    _check_module(ref, top)

    def call_module() -> None:
        try:
            importlib.import_module(ref)
        except ModuleNotFoundError as err:
            if err.name is not None and (ref == err.name or ref.startswith(err.name + ".")):
                raise _not_found(ref) from None
            raise

    _MODULES[ref] = run_import(ref, call_module, root=ref, package=top, verb="import", own=True)


def _check_module(ref: str, top: str) -> None:
    """Refuse fctl's and the standard library's modules before anything of ``ref`` runs."""
    if top == "fctl":
        raise ImportFailed(f"use {ref}: a module of fctl itself, not user code")
    if top in sys.stdlib_module_names:
        raise ImportFailed(f"use {ref}: a module of Python's standard library, which registers no laws")
    try:
        spec = importlib.util.find_spec(top)  # a top-level name: finds without running it
    except (ImportError, ValueError):
        spec = None
    if spec is None:
        raise _not_found(ref)
    origin = spec.origin or next(iter(spec.submodule_search_locations or ()), None)
    if origin and Path(origin).resolve().is_relative_to(FCTL_DIR):
        raise ImportFailed(f"use {ref}: a module inside fctl's installation, not user code")


def _not_found(ref: str) -> ImportFailed:
    return ImportFailed(
        f"no module or {ENTRY_POINT_GROUP} entry point called {ref!r}",
        hint='a file is written in quotes: use "laws/mine.py"',
    )


def user_code_inputs(uses: Iterable[ast.UseStmt], base_dir: Path | None) -> dict[str, str]:
    """The user's files that the mission's used code imported, with their sha256 when loaded:
    part of a run's inputs. A used file itself is left out (``mission_sha256`` covers it); a
    used module's own file is in (an entry point's module is found only by importing it)."""
    out: dict[str, str] = {}
    for stmt in uses:
        if stmt.kind == "file":
            try:
                loaded = _LOADED.get(resolve_use(stmt.ref, base_dir))
            except FctlError:
                continue
            imports = loaded.imports if loaded is not None else ()
        else:
            imports = _MODULES.get(stmt.ref, ())
        out.update((str(path), digest) for path, digest in imports)
    return out


def _ident(stem: str) -> str:
    return re.sub(r"\W", "_", stem)


def used_files(uses: Iterable[ast.UseStmt], base_dir: Path | None) -> list[Path]:
    """The files a mission's ``use`` statements name (modules: their source file, if any)."""
    out: list[Path] = []
    for stmt in uses:
        try:
            if stmt.kind == "file":
                out.append(resolve_use(stmt.ref, base_dir))
            elif (found := _module_file(stmt.ref)) is not None:
                out.append(found)
        except (FctlError, ImportError, ValueError):
            continue  # loading reports it; the digest covers what can be read
    return out


def _module_file(ref: str) -> Path | None:
    """The source file of module ``ref``, found without running any of its packages."""
    module = sys.modules.get(ref)
    if module is not None:
        file = getattr(module, "__file__", None)
        return Path(file) if isinstance(file, str) else None
    parts = ref.split(".")
    spec = importlib.util.find_spec(parts[0])  # a top-level name is found without running it
    for i in range(1, len(parts)):
        if spec is None or not spec.submodule_search_locations:
            return None
        spec = importlib.machinery.PathFinder.find_spec(".".join(parts[: i + 1]), list(spec.submodule_search_locations))
    if spec is None or not spec.origin or not Path(spec.origin).is_file():
        return None
    return Path(spec.origin)


def mission_sha256(text: str, uses: Iterable[ast.UseStmt], base_dir: Path | None) -> str:
    """The sha256 of a mission's text and, when it uses any, of every used file's content."""
    files = used_files(uses, base_dir)
    h = hashlib.sha256(text.encode("utf-8"))
    if not files:
        return h.hexdigest()
    for path in files:
        h.update(b"\0use\0" + str(path).encode() + b"\0")
        h.update(path.read_bytes())
    return h.hexdigest()


def file_sha256(path: Path) -> str:
    """``mission_sha256`` of a mission file (what a batch compares to reuse a run)."""
    from fctl.dsl.parse import read_mission

    text = read_mission(path)
    norm = text.lstrip("\ufeff").replace("\r\n", "\n").replace("\r", "\n")
    uses = use_statements(norm, str(path))
    if not uses:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    return mission_sha256(text, uses, path.parent)


def forget_user_code() -> None:
    """Unregister every law, event, drive and sensor that user code registered, and forget what
    was loaded.

    For tests and notebooks that load different files under the same names in one process.
    """
    from fctl.registry.drives import all_drives, unregister_drive
    from fctl.registry.events import all_events, unregister_event
    from fctl.registry.laws import all_laws, unregister_law
    from fctl.registry.sensors import all_sensors, unregister_sensor

    for name, law in all_laws().items():
        if not law.builtin:
            unregister_law(name)
    for name, ev in all_events().items():
        if not ev.builtin:
            unregister_event(name)
    for name, drive in all_drives().items():
        if not drive.builtin:
            unregister_drive(name)
    for name, sensor in all_sensors().items():
        if not sensor.builtin:
            unregister_sensor(name)
    for loaded in _LOADED.values():
        sys.modules.pop(loaded.module, None)
    _LOADED.clear()
    _MODULES.clear()
