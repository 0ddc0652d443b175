"""trajectory.csv's rows of a tick as ``repr``'s bytes, formatted in a few C calls.

``repr`` of a double costs ~0.3 us here (its shortest round-trip digits), which made the text of
a small team's tick (~60 values) ~23 us of Python, a fifth of a 4-robot sweep's time.
orjson writes the same shortest digits (a correctly rounded shortest decimal is unique, and both
break ties towards the nearer one) in C, and its text equals ``repr``'s except for two kinds of
value, each recognisable in its output:

- non-finite values, which it writes as ``null``;
- 0 < |x| < 1e-4, written positionally (``0.00001``) or with a one-digit exponent (``1e-9``)
  where repr writes ``1e-05`` and ``1e-09``;

so a tick whose text holds ``null``, ``e-`` or a ``0.0000`` prefix has those fields replaced by
``repr``'s own. Integers (the ``lost`` flag) are written as ``repr`` writes them too; the
columns are floats or integers (orjson would write a bool as ``true``).

A row's constant text (the robot and target ids) and its mode's name go into a ``%`` template
per pattern of modes; orjson writes every value column-major in one call, and one
``itemgetter`` per run puts them in row order.
"""

from __future__ import annotations

import operator
import sys
from collections.abc import Iterable, Mapping, Sequence

import numpy as np
import orjson

# A small tick's fields whose text is not repr's: "null", a "0.0000" or "-0.0000" prefix, or an
# "e-" anywhere; found by searching the text for these, not by a Python pass over every field.
_ODD_TEXT = (b"null", b"e-", b"0.0000")
_SMALL = (b"0.0000", b"-0.0000")
# Up to this many values a tick's fields are looked at in Python; more, by numpy on the columns.
_SCAN_MAX = 64
# The magnitudes orjson writes as repr does, besides 0 (nan fails both comparisons).
_ORJSON_MIN, _MAX = 1e-4, sys.float_info.max
# Patterns of modes kept per formatter: a long run whose modes flicker does not grow memory.
_MAX_TEMPLATES = 256


def _odd_fields(flat: bytes, fields: list[bytes]) -> list[int]:
    """The indices, in order, of ``fields`` (``flat`` split at its commas) that are ``null``,
    hold ``e-`` or start with ``0.0000`` or ``-0.0000``: each occurrence of those texts found by
    ``bytes.find``, its field's index by the commas before it. Such fields are few (rounding noise
    below 1e-4), so this costs a few C calls where a pass over a tick's fields cost ~0.5 us each."""
    found = []
    for text in _ODD_TEXT:
        at = flat.find(text)
        while at >= 0:
            found.append(at)
            at = flat.find(text, at + 1)
    found.sort()
    out: list[int] = []
    i = last = 0
    for at in found:
        i += flat.count(b",", last, at)
        last = at
        if out and out[-1] == i:
            continue
        f = fields[i]
        if f == b"null" or b"e-" in f or f.startswith(_SMALL):  # not "10.00003"
            out.append(i)
    return out


class TickRows:
    """Formats the rows of ``runs`` runs of the same team (``heads``: "robot,target" per robot
    of one run; ``modes``: the mode names), one bytes object a run per tick.

    ``cols`` holds ``before`` and ``after`` (the value columns either side of the mode name),
    each of ``runs * len(heads)`` values, run after run.
    """

    def __init__(self, heads: Sequence[str], modes: Sequence[str], before: Sequence[str], after: Sequence[str], runs: int = 1) -> None:
        self.heads = [h.replace("%", "%%").encode() for h in heads]
        self.modes = [m.replace("%", "%%").encode() for m in modes]
        self.order = (*before, *after)
        self.before = len(before)
        self.n = len(heads)
        self.runs = runs
        total = runs * self.n
        # Field 0 is t; then each column's values, run after run: column j, robot r at 1 + j*total + r.
        self.getters = [
            operator.itemgetter(*[i for r in range(m * self.n, (m + 1) * self.n) for i in (0, *(1 + j * total + r for j in range(len(self.order))))])
            for m in range(runs)
        ]
        self.templates: dict[bytes, bytes] = {}

    def format(self, t: float, cols: Mapping[str, np.ndarray], mode: np.ndarray) -> list[bytes]:
        lists = [cols[c].tolist() for c in self.order]
        blob = orjson.dumps([t, *lists])
        flat = blob.translate(None, b"[]")
        fields = flat.split(b",")
        total = self.runs * self.n
        if total > _SCAN_MAX:
            for i, text in self._mended(t, cols):
                fields[i] = text
        elif b"null" in blob or b"e-" in blob or b"0.0000" in blob:
            for i in _odd_fields(flat, fields):
                fields[i] = repr(t if i == 0 else lists[(i - 1) // total][(i - 1) % total]).encode()
        keys = np.ascontiguousarray(mode, dtype=np.int64).tobytes()
        width = 8 * self.n
        return [self._template(keys[m * width : (m + 1) * width]) % get(fields) for m, get in enumerate(self.getters)]

    def _mended(self, t: float, cols: Mapping[str, np.ndarray]) -> Iterable[tuple[int, bytes]]:
        """The fields orjson writes otherwise and repr's text for each, found by numpy on the
        float columns; repr runs once per distinct double (the rounding noise that makes most
        of them, ~1e-17, repeats across robots)."""
        total = self.runs * self.n
        out: list[tuple[int, bytes]] = [] if _same_text(t) else [(0, repr(t).encode())]
        at = [j for j, c in enumerate(self.order) if cols[c].dtype.kind == "f"]
        if not at:
            return out
        values = np.stack([cols[self.order[j]] for j in at]).astype(np.float64, copy=False)
        a = np.abs(values)
        ok = (a >= _ORJSON_MIN) & (a <= _MAX)
        ok |= a == 0.0
        bad = np.flatnonzero(~ok)
        if not bad.size:
            return out
        bits, which = np.unique(values.ravel()[bad].view(np.int64), return_inverse=True)
        texts = [repr(v).encode() for v in bits.view(np.float64).tolist()]
        where = (1 + np.array(at)[bad // total] * total + bad % total).tolist()
        out += zip(where, map(texts.__getitem__, which.ravel().tolist()), strict=True)
        return out

    def _template(self, key: bytes) -> bytes:
        found = self.templates.get(key)
        if found is None:
            if len(self.templates) >= _MAX_TEMPLATES:
                self.templates.clear()
            before = b",".join([b"%b"] * self.before)
            after = b",".join([b"%b"] * (len(self.order) - self.before))
            modes = np.frombuffer(key, dtype=np.int64).tolist()
            found = b"".join(
                b"%b," + head + b"," + before + b"," + self.modes[m] + b"," + after + b"\n"
                for head, m in zip(self.heads, modes, strict=True)
            )
            self.templates[key] = found
        return found


def _same_text(x: float) -> bool:
    """Whether orjson writes ``x`` as repr does (above)."""
    return x == 0.0 or _ORJSON_MIN <= abs(x) <= _MAX
