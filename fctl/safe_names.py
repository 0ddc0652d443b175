"""Folder names derived from user input that cannot leave their parent.

Every folder name fctl derives from a mission's name or file stem, a test path or a batch run
id's parts goes through ``safe_name``; ``child_folder`` joins such names under a root and
refuses a result outside it (``fctl.paths.inside``).
"""

from __future__ import annotations

import hashlib
import re
from pathlib import Path

from fctl.errors import PathError
from fctl.paths import inside

# Characters a derived folder name keeps as they are; anything else would need quoting in a shell
# or an URL, or is not portable across file systems.
_UNSAFE_CHARS = re.compile(r"[^A-Za-z0-9._+=,~-]")
# Many file systems cap a path component at 255 bytes; the hash suffix keeps shortened names apart.
MAX_NAME = 120


def safe_name(text: str) -> str:
    """``text`` as one folder name that cannot leave its parent: never ``.``, ``..``, empty,
    absolute or containing a separator.

    Every folder name fctl derives from user input (a mission's name or file stem, a test path,
    a batch run id's parts) goes through here, so a mission file called ``...mission`` gets the
    folder ``__`` and not the parent of ``--out``. Names that had to be changed or shortened get
    a hash of the original, so two different inputs do not share a folder.
    """
    name = _UNSAFE_CHARS.sub("_", text)
    # A leading dot makes "." and ".." (and hidden folders): turn every leading dot into "_".
    stripped = name.lstrip(".")
    name = "_" * (len(name) - len(stripped)) + stripped
    if not name:
        name = "_"
    if name != text or len(name) > MAX_NAME:
        digest = hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()[:8]
        name = f"{name[:MAX_NAME]}~{digest}"
    return name


def child_folder(root: Path, *names: str) -> Path:
    """``root / name / ...`` with each name made safe; raises if the result would leave ``root``."""
    path = root.joinpath(*(safe_name(n) for n in names))
    if not inside(path, root):  # symlinks inside root could still point away
        raise PathError(path, f"the folder would lie outside {root}")
    return path
