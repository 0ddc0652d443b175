"""``use``: a mission loads the user code that registers its laws and events.

``use "laws/pursuit.py"`` runs a Python file, resolved like a ``world`` path (next to the
mission, inside its folder or the data root: ``fctl.paths.resolve_reference``); ``use pkg.mod``
imports an installed module, or loads the entry point of that name in the group
``fctl.plugins`` (calling it when it is a function). What the code registers
(``fctl.registry.register_law`` / ``register_event``) then works like a built-in in every
command, in whichever process compiles the mission (batch workers, Ray included).

A file is run once per process and content: using it again (two missions of one
``fctl test``, every run of a batch worker) finds it loaded. A file that fails is a
``UserCodeError`` at the ``use`` statement with the user's own traceback.

The mission's sha256 (``mission_sha256``) covers the text of every file it uses, so a batch
reruns when a law's code changes; a mission without ``use`` keeps the sha256 of its text.

Typical use::

    uses = use_statements(text, "m.mission")     # the use statements alone, with their spans
    load_uses(uses, text, Path("missions"))
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import re
import sys
import traceback
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path
from types import ModuleType

from fctl.dsl import ast
from fctl.errors import FctlError, SourceError, Span

ENTRY_POINT_GROUP = "fctl.plugins"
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


# What this process has loaded: resolved path -> content digest and module name. A registry
# is process-wide by nature (like sys.modules), and so is the record of what filled it.
_LOADED: dict[Path, _Loaded] = {}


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
    """Load every ``use`` in order; the first failure raises a UserCodeError."""
    lines = text.split("\n")
    for stmt in uses:
        line = lines[stmt.span.line - 1] if 1 <= stmt.span.line <= len(lines) else None
        try:
            if stmt.kind == "file":
                path = resolve_use(stmt.ref, base_dir)
                load_file(path)
                _check_grammar(path)
            else:
                load_module(stmt.ref)
                _check_grammar(None)
        except UserCodeError:
            raise
        except _Failed as failed:
            raise UserCodeError(
                failed.message, stmt.span, detail=failed.detail, hint=failed.hint, source_line=line
            ) from None
        except FctlError as err:
            raise UserCodeError(
                f"use {stmt.ref!r}: {err.message}", stmt.span, hint=err.hint, source_line=line
            ) from None


class _Failed(Exception):
    def __init__(self, message: str, detail: str = "", hint: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.detail = detail
        self.hint = hint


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
        raise _Failed(err.message, hint=err.hint) from None


def _forget(path: Path) -> None:
    from fctl.registry.events import all_events, unregister_event
    from fctl.registry.laws import all_laws, unregister_law

    for name, law in all_laws().items():
        if law.origin == str(path):
            unregister_law(name)
    for name, ev in all_events().items():
        if ev.origin == str(path):
            unregister_event(name)
    loaded = _LOADED.pop(path, None)
    if loaded is not None:
        sys.modules.pop(loaded.module, None)


def resolve_use(ref: str, base_dir: Path | None) -> Path:
    """The Python file ``use "ref"`` names, under the rules of world paths."""
    from fctl.paths import resolve_reference

    return resolve_reference(ref, "python", base_dir)


def load_file(path: Path) -> None:
    """Run a user's file once per content; raises _Failed with its traceback."""
    path = path.resolve()
    data = path.read_bytes()
    digest = hashlib.sha256(data).hexdigest()
    known = _LOADED.get(path)
    if known is not None and known.sha256 == digest:
        return
    name = _MODULE_PREFIX + hashlib.sha256(str(path).encode()).hexdigest()[:12] + "_" + _ident(path.stem)
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:  # pragma: no cover - a .py path always has one
        raise _Failed(f"cannot load {path} as Python")
    module = importlib.util.module_from_spec(spec)
    # In sys.modules while it runs, so that registrations can name their file and pickling
    # (dataclasses, Ray) finds the module.
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except Exception as err:  # noqa: BLE001 - any error in user code is reported, located
        del sys.modules[name]
        raise _Failed(
            f"cannot load {path.name}: {_what(err)}", detail=_user_traceback(err)
        ) from None
    _LOADED[path] = _Loaded(digest, name)


def load_module(ref: str) -> None:
    """Import ``ref`` (a module, or an entry point of ``fctl.plugins``); raises _Failed."""
    points = [ep for ep in entry_points(group=ENTRY_POINT_GROUP) if ep.name == ref]
    try:
        if points:
            obj = points[0].load()
            if callable(obj) and not isinstance(obj, ModuleType):
                obj()
            return
        importlib.import_module(ref)
    except ModuleNotFoundError as err:
        if err.name is not None and (ref == err.name or ref.startswith(err.name + ".")):
            raise _Failed(
                f"no module or {ENTRY_POINT_GROUP} entry point called {ref!r}",
                hint='a file is written in quotes: use "laws/mine.py"',
            ) from None
        raise _Failed(f"cannot import {ref}: {err}", detail=_user_traceback(err)) from None
    except Exception as err:  # noqa: BLE001 - any error in user code is reported, located
        raise _Failed(f"cannot import {ref}: {_what(err)}", detail=_user_traceback(err)) from None


def _what(err: Exception) -> str:
    """An exception in a line: a registry refusal as fctl says it, others with their type."""
    if isinstance(err, FctlError):
        return err.message + (f" ({err.hint})" if err.hint else "")
    return f"{type(err).__name__}: {err}"


def _user_traceback(err: BaseException) -> str:
    """The traceback from the user's own frames on (fctl's and importlib's left out)."""
    frames = traceback.extract_tb(err.__traceback__)
    mine = [
        f for f in frames if not f.filename.startswith(_FCTL_DIR) and not f.filename.startswith("<frozen")
    ]
    lines = ["Traceback (most recent call last):\n", *traceback.format_list(mine)]
    lines += traceback.format_exception_only(type(err), err)
    return "".join(lines)


# fctl's own source folder: frames in it are the loader's, not the user's.
_FCTL_DIR = str(Path(__file__).resolve().parents[1]) + "/"


def _ident(stem: str) -> str:
    return re.sub(r"\W", "_", stem)


def used_files(uses: Iterable[ast.UseStmt], base_dir: Path | None) -> list[Path]:
    """The files a mission's ``use`` statements name (modules: their source file, if any)."""
    out: list[Path] = []
    for stmt in uses:
        try:
            if stmt.kind == "file":
                out.append(resolve_use(stmt.ref, base_dir))
            else:
                spec = importlib.util.find_spec(stmt.ref)
                if spec is not None and spec.origin and Path(spec.origin).is_file():
                    out.append(Path(spec.origin))
        except (FctlError, ImportError, ValueError):
            continue  # loading reports it; the digest covers what can be read
    return out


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
    """Unregister every law and event that user code registered, and forget what was loaded.

    For tests and notebooks that load different files under the same names in one process.
    """
    from fctl.registry.events import all_events, unregister_event
    from fctl.registry.laws import all_laws, unregister_law

    for name, law in all_laws().items():
        if not law.builtin:
            unregister_law(name)
    for name, ev in all_events().items():
        if not ev.builtin:
            unregister_event(name)
    for loaded in _LOADED.values():
        sys.modules.pop(loaded.module, None)
    _LOADED.clear()
