"""Where a run came from: the software it ran on and every file that shaped it.

summary.json's ``versions`` (``versions``: Python, fctl, PyBullet, numpy and ``fctl_source``, a
digest of fctl's own source files) and ``inputs`` (``input_files``: world, robot profiles, URDFs
and meshes with their sha256), gathered by ``summary_extra``; a batch reruns a run only when its
``run.json`` still matches them (``fctl.batch.worker``).
"""

from __future__ import annotations

import functools
import hashlib
import platform
from pathlib import Path
from typing import Any


def versions() -> dict[str, str]:
    """The software a run depends on; ``fctl_source`` tells apart two checkouts of one version."""
    return dict(_versions())


@functools.cache
def _versions() -> tuple[tuple[str, str], ...]:
    # Cached like source_digest: the installed packages do not change under a running process,
    # and looking them up scans sys.path (~3 ms, paid by every run of a group otherwise).
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for pkg in ("fctl", "pybullet", "numpy"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = "unknown"
    out["fctl_source"] = source_digest()
    return tuple(out.items())


@functools.cache
def source_digest() -> str:
    """sha256 over fctl's own source files: a code change changes what a run may write.

    Cached: the package does not change under a running process.
    """
    root = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*")):
        if path.suffix in (".py", ".lark") and path.is_file():
            digest.update(path.relative_to(root).as_posix().encode() + b"\0")
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def input_files(scenario: Any) -> dict[str, str]:
    """Every file besides the mission that shapes a run, with its sha256: the world, the robot
    profile, its URDFs and their meshes (a batch reuses a run only while all are unchanged)."""
    from fctl.paths import check_urdf

    files: list[Path] = []
    # The team's profile, then each robot's own (a mixed team); each file once.
    profiles = [scenario.robot, *getattr(scenario, "profiles", ())]
    source = getattr(scenario.world, "source", None)
    if source is not None:
        files.append(Path(source))
    for profile in dict.fromkeys(profiles):
        if getattr(profile, "source", None) is not None:
            files.append(Path(profile.source))
    for profile in dict.fromkeys(profiles):
        for urdf in (profile.urdf, profile.kinematic_urdf):
            files.append(Path(urdf))
            files.extend(check_urdf(Path(urdf)))
    return {str(p): file_sha256(p) for p in dict.fromkeys(files)}


def file_sha256(path: Path) -> str:
    """The file's sha256, or "missing" when it cannot be read (which no hash equals)."""
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return "missing"


def summary_extra(path: Path, compiled: Any, scenario: Any) -> dict[str, Any]:
    """What summary.json records besides the run's own numbers: the mission and its inputs."""
    return {
        "mission": str(path),
        "mission_sha256": compiled.sha256,
        "parameters": compiled.parameters,
        "versions": versions(),
        # The user's modules its `use`d code imported: a batch reruns when one of them changes.
        "inputs": {**input_files(scenario), **compiled.user_code},
    }
