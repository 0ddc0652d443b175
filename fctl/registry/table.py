"""The mechanics both registries share: named entries of one kind, the built-in ones imported
from one package on first use, a taken name refused unless the same file registers it again.

``fctl.registry.laws`` and ``fctl.registry.events`` each hold one ``Registry``; what an entry
is (a ``Law``, an ``EventType``) and how it is declared stays theirs.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys
from collections.abc import Callable, Mapping
from typing import Any, Generic, Protocol, TypeVar

from fctl.errors import FctlError, did_you_mean


class RegistryError(FctlError):
    """A law (or event) registered twice, under a bad name, or with a malformed declaration."""


class Entry(Protocol):
    @property
    def origin(self) -> str: ...

    @property
    def builtin(self) -> bool: ...


E = TypeVar("E", bound=Entry)


def origin_of(fn: Callable[..., Any], package: str) -> tuple[str, bool]:
    """(where ``fn`` was defined, for messages, and whether it is one of ``package``'s own).

    A user's file loaded by ``use`` is named by its path, an installed module by its name.
    """
    module = getattr(fn, "__module__", "") or ""
    builtin = module.startswith(package + ".")
    if builtin:
        return module, True
    path = getattr(sys.modules.get(module), "__file__", None)
    return (str(path) if path else module or "?"), False


class Registry(Generic[E]):
    """The entries of one kind (``kind`` = "law", "event"), by name."""

    def __init__(self, kind: str, package: str) -> None:
        self.kind = kind
        self.package = package
        self._entries: dict[str, E] = {}
        self._loading = False
        self._loaded = False

    def ensure_builtins(self) -> None:
        """Import every module of the built-in package: each registers its entries on import."""
        if self._loaded or self._loading:
            return
        self._loading = True
        try:
            pkg = importlib.import_module(self.package)
            for info in sorted(pkgutil.iter_modules(pkg.__path__), key=lambda m: m.name):
                importlib.import_module(f"{pkg.__name__}.{info.name}")
        finally:
            self._loading = False
        self._loaded = True

    def origin_of(self, fn: Callable[..., Any]) -> tuple[str, bool]:
        """Where ``fn`` comes from; a user's registration first loads the built-ins, so that a
        name already taken by one of them is refused whatever the import order."""
        origin, builtin = origin_of(fn, self.package)
        if not builtin:
            self.ensure_builtins()
        return origin, builtin

    def describe_origin(self, builtin: bool, origin: str) -> str:
        article = "an" if self.kind[0] in "aeiou" else "a"
        return f"the built-in {self.kind} of {origin}" if builtin else f"{article} {self.kind} registered by {origin}"

    def check_free(self, name: str, origin: str, builtin: bool) -> None:
        """Refuse a taken name. The same file loaded again (its text changed, in a notebook)
        replaces its own entries; any other registration under a taken name is refused."""
        prior = self._entries.get(name)
        if prior is not None and not (prior.origin == origin and not builtin):
            raise RegistryError(
                f"the {self.kind} name {name!r} registered by {origin} is already taken by "
                f"{self.describe_origin(prior.builtin, prior.origin)}; register yours under another name"
            )

    def check_compilable(self, name: str, compilable: Any, builtin: bool, opcodes: Mapping[str, int], home: str) -> None:
        """Refuse ``compilable`` unless it is True and the entry is a built-in with a compiled
        twin in ``opcodes`` (the table of the module ``home``)."""
        if compilable is not True:
            raise RegistryError(f"{self.kind} {name!r}: compilable must be True or False, got {compilable!r}")
        if not builtin or name not in opcodes:
            raise RegistryError(
                f"{self.kind} {name!r}: compilable=True needs a compiled twin of the {self.kind} in {home} "
                f"(built-in {self.kind}s only: {', '.join(sorted(opcodes))}); a user's {self.kind} runs in Python"
            )

    def put(self, name: str, entry: E) -> None:
        self._entries[name] = entry

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def get(self, name: str) -> E:
        self.ensure_builtins()
        try:
            return self._entries[name]
        except KeyError:
            raise RegistryError(
                f"unknown {self.kind} {name!r}", hint=did_you_mean(name, self._entries)
            ) from None

    def names(self) -> list[str]:
        self.ensure_builtins()
        return list(self._entries)

    def all(self) -> Mapping[str, E]:
        self.ensure_builtins()
        return dict(self._entries)

    def unregister(self, name: str) -> None:
        """Remove a user's entry (tests and notebooks re-registering one); built-ins stay."""
        entry = self._entries.get(name)
        if entry is not None and not entry.builtin:
            del self._entries[name]
