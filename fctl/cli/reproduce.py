"""``python -m fctl.reproduce [--out DIR] [--docs]``: the reproduction report's command line.

Exit status 0 when every expectation of every mission held, 1 otherwise.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from fctl.cli.status import EXIT_FAILED, EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    from fctl.reproduce import reproduce

    parser = argparse.ArgumentParser(
        prog="python -m fctl.reproduce",
        description="Run the paper's experiments and write the reproduction report.",
    )
    parser.add_argument(
        "--out", type=Path, default=Path("runs") / "reproduce", help="output directory"
    )
    parser.add_argument(
        "--docs", action="store_true", help="also write docs/reproduction.md and docs/images/"
    )
    a = parser.parse_args(argv)
    failed = reproduce(a.out, a.docs, log=print)
    return EXIT_OK if not failed else EXIT_FAILED
