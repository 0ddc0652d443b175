"""``fctl check`` and ``fctl fmt``: static checks and the canonical form of missions."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from fctl.cli.status import EXIT_OK, EXIT_USAGE, err


def cmd_check(a: argparse.Namespace) -> int:
    from fctl.dsl import check_file
    from fctl.missiontest import find_missions

    paths: list[Path] = []
    for given in a.missions:
        # A folder means every .mission file under it, as for `fctl test` and `fctl batch`;
        # a file is checked whatever its name.
        if given.is_dir():
            found = find_missions([given])
            if not found:
                err(f"{given}: error: no .mission files in this folder")
                return EXIT_USAGE
            paths.extend(found)
        else:
            paths.append(given)
    status = EXIT_OK
    for path in paths:
        code, text = check_file(path, dict(a.overrides))
        if text:
            (sys.stdout if code == EXIT_OK else sys.stderr).write(text.rstrip("\n") + "\n")
        status = max(status, code)
    return status


def cmd_fmt(a: argparse.Namespace) -> int:
    from fctl.dsl import format_file

    status = EXIT_OK
    for path in a.missions:
        code, text = format_file(path, check=a.check)
        if text:
            # The diff of `fmt --check` is output (as for `diff`), errors go to stderr.
            if code == 1:
                print(text.rstrip("\n"))
            else:
                err(text)
        status = max(status, code)
    return status
