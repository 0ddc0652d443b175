"""The numba twin of ``fctl.results.record``'s repr arithmetic, for a small team's rows.

A 17-digit double's ``repr`` costs CPython about a microsecond (its dtoa works in big
integers), so a few robots' trajectory rows cost a tick ~60 of them. ``value_fields`` computes
the same bytes as ``record._shortest_digits`` and ``record._positional`` do, value by value,
with the same exact integer arithmetic (a value it cannot write, an ``ok`` of False there, is
left to repr itself: ``TickRows`` fills it in), and ``assemble`` joins a tick's fields into its
rows.

Imported by ``record`` only where numba is already loaded (a run with the fast kernels): the
bytes are repr's either way, so the choice changes how long a row takes, never what it says.

Typical use::

    rows = TickRows(["1,0", "2,1"], ["abreast", "convoy"], before=5)   # RunWriter's heads, modes
    data = rows(t, columns, mode)       # bytes, or None: columns this cannot write (repr's path)

``TickRows`` calls ``tick_rows`` (``value_fields`` and ``assemble`` in one call) once a tick,
and ``assemble`` again on a tick with a value left for repr.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

jit = njit(cache=True, nogil=True, error_model="numpy")
jit_inline = njit(cache=True, nogil=True, error_model="numpy", inline="always")  # a step of _digits, its divisor a constant

WIDTH = 25  # a field's bytes: the longest repr of a double has 24
# From here on a value goes through repr itself (record._FAST_MAX: every integer digit within
# the 17 computed).
FAST_MAX = 1e14
EXACT_INT = 2.0**53  # integers a double holds exactly
# 5**k for k = 16 - E up to 27, the last a 64-bit integer holds: record's arithmetic then goes
# on below its domain's 1e-4 (E = -4, k = 20), to about 1e-8, where its bound on r (the bits
# below the 17 digits) stops it; so does a trajectory's noise about zero (y, beta ~ 1e-7).
_POW5 = np.array([5**k for k in range(28)], dtype=np.uint64)
_U = np.uint64
_ZERO, _POINT, _MINUS, _COMMA, _NEWLINE = ord("0"), ord("."), ord("-"), ord(","), ord("\n")


class TickRows:
    """A small team's trajectory rows, the bytes ``RunWriter._rows_by_repr`` writes: the head
    of each robot (``heads``: "robot,target"), its ``before`` first columns, its mode's name
    (``modes``), the other columns."""

    def __init__(self, heads: Sequence[str], modes: Sequence[str], before: int) -> None:
        self.heads, self.head_len = _table(heads)
        self.modes, self.mode_len = _table(modes)
        self.before = before
        self._integer: tuple[tuple[np.dtype, ...], np.ndarray | None] = ((), None)  # the columns' dtypes, and which are integers
        self._fields = np.zeros((0, WIDTH), dtype=np.uint8)
        self._out = np.zeros(0, dtype=np.uint8)

    def __call__(self, t: float, columns: Sequence[np.ndarray], mode: np.ndarray) -> bytes | None:
        """The rows of one tick, or None for columns it does not write (not one value per
        robot, booleans, long doubles): those go through repr."""
        integer = self._integers(columns)
        if integer is None:
            return None
        n = len(self.heads)
        try:
            values = np.array(columns, dtype=np.float64)
        except ValueError:  # columns of other lengths
            return None
        if values.shape != (len(columns), n):
            return None
        if len(self._fields) < values.size:
            self._fields = np.zeros((values.size, WIDTH), dtype=np.uint8)
        stamp = np.frombuffer(repr(float(t)).encode(), dtype=np.uint8)
        bound = n * (len(stamp) + self.heads.shape[1] + self.modes.shape[1] + len(columns) * (WIDTH + 1) + 3)
        if len(self._out) < bound:
            self._out = np.zeros(bound, dtype=np.uint8)
        fields, out = self._fields, self._out
        size, lengths = tick_rows(stamp, self.heads, self.head_len, values, values.view(np.uint64), integer, fields, self.before, self.modes, self.mode_len, mode, out)
        if size < 0:  # values for repr itself, of the very scalar repr's path takes (tolist's)
            for row in np.flatnonzero(lengths < 0).tolist():
                text = repr(columns[row // n][row % n].item()).encode()
                fields[row, : len(text)] = np.frombuffer(text, dtype=np.uint8)
                lengths[row] = len(text)
            size = assemble(stamp, self.heads, self.head_len, fields, lengths, self.before, self.modes, self.mode_len, mode, out)
        return out[:size].tobytes()

    def _integers(self, columns: Sequence[np.ndarray]) -> np.ndarray | None:
        """Which columns are integers (str of each value), None if one is neither that nor a
        float a double holds (made once for the columns' dtypes)."""
        dtypes = tuple([c.dtype for c in columns])
        if dtypes != self._integer[0]:
            ok = all(d.kind in "fiu" and d.itemsize <= 8 for d in dtypes)
            self._integer = (dtypes, np.array([d.kind in "iu" for d in dtypes], dtype=np.bool_) if ok else None)
        return self._integer[1]


def _table(texts: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """Strings as (n, width) UTF-8 rows padded with NUL bytes, and their lengths in bytes."""
    encoded = [s.encode("utf-8") for s in texts]
    width = max([1, *map(len, encoded)])
    table = np.array(encoded, dtype=f"S{width}").view(np.uint8).reshape(len(encoded), width)
    return table, np.array([len(b) for b in encoded], dtype=np.int64)


@jit
def _digits(a, bits):  # type: ignore[no-untyped-def]
    """``record._shortest_digits`` of one positive double ``a`` below FAST_MAX, of IEEE bits
    ``bits``: (17 digits, E, ok); ok is False outside the bounds on k and r (``_POW5``)."""
    frac = bits & _U((1 << 52) - 1)
    m = frac | _U(1 << 52)
    q = np.int64(bits >> _U(52)) - 1075
    e = np.int64(math.floor(math.log10(a)))  # may be off by one next to a power of ten: ok says
    k = 16 - e
    r = -q - k
    if frac == _U(0) or k < 0 or k >= len(_POW5) or r < 1 or r > 56:
        return _U(0), e, False
    rc = _U(r)
    f = _POW5[k]
    low32 = _U(0xFFFFFFFF)
    m0, m1, f0, f1 = m & low32, m >> _U(32), f & low32, f >> _U(32)
    lo = m0 * f0
    mid = m1 * f0 + m0 * f1
    low = lo + (mid << _U(32))
    high = m1 * f1 + (mid >> _U(32)) + (_U(1) if low < lo else _U(0))
    i17 = (high << (_U(64) - rc)) | (low >> rc)
    rem = low & ((_U(1) << rc) - _U(1))
    if i17 < _U(10**16) or i17 >= _U(10**17):
        return _U(0), e, False
    # 15, 16, 17 digits, each step a constant (its divisions multiplications)
    state, chosen = _round_to(i17, rem, rc, f, _U(100))
    if state == _NEXT:
        state, chosen = _round_to(i17, rem, rc, f, _U(10))
    if state == _NEXT:
        state, chosen = _round_to(i17, rem, rc, f, _U(1))
    if state != _FITS:
        return _U(0), e, False
    if chosen == _U(10**17):  # 9.99..95 rounded up to 10.0
        return _U(10**16), e + 1, True
    return chosen, e, True


_NEXT, _FITS, _AMBIGUOUS = 0, 1, 2


@jit_inline
def _round_to(i17, rem, rc, ulp, step):  # type: ignore[no-untyped-def]
    """One precision of ``record._shortest_digits``: ``i17`` rounded to a multiple of ``step``
    if that reads back to the double (_FITS), _AMBIGUOUS at a distance of exactly half a step or
    half an ulp (repr decides), else _NEXT (a finer precision)."""
    below = (i17 % step) * (_U(1) << rc) + rem
    span = step << rc
    up = _U(2) * below > span
    dist = span - below if up else below
    if _U(2) * below == span or _U(2) * dist == ulp:
        return _AMBIGUOUS, _U(0)
    if _U(2) * dist < ulp:
        return _FITS, (i17 // step + (_U(1) if up else _U(0))) * step
    return _NEXT, _U(0)


@jit
def _positional(neg, digits, e, out):  # type: ignore[no-untyped-def]
    """``record._positional``'s text of -1**neg * digits * 10**(e - 16) into ``out``; its
    length: the digits up to the last non-zero one and at least the integer part, a point
    after digit E (E >= 0) or "0." and zeros before them (E < 0), and the 0 of ".0"."""
    sig = digits
    count = 17  # digits up to the last non-zero one
    while count > 1 and sig % _U(10) == _U(0):
        sig //= _U(10)
        count -= 1
    keep = max(e + 1, count)
    first = 1 if neg else 0
    if neg:
        out[0] = _MINUS
    if e < 0:
        out[first] = _ZERO
        out[first + 1] = _POINT
        for z in range(-e - 1):
            out[first + 2 + z] = _ZERO
        first += 1 - e
    for i in range(keep - 1, -1, -1):  # digit i, after the point when past digit E
        at = first + i + (1 if 0 <= e < i else 0)
        if i < count:
            out[at] = _ZERO + np.uint8(sig % _U(10))
            sig //= _U(10)
        else:
            out[at] = _ZERO
    n = first + keep
    if e >= 0:
        out[first + e + 1] = _POINT
        n += 1
        if count <= e + 1:  # the 0 of ".0"
            out[n] = _ZERO
            n += 1
    return n


@jit
def _exponent(neg, digits, e, out):  # type: ignore[no-untyped-def]
    """repr's text of -1**neg * digits * 10**(e - 16) for -100 < E < -4: the first digit, a
    point and the others up to the last non-zero one (none: no point), "e-" and |E| in two
    digits; its length."""
    sig = digits
    count = 17
    while count > 1 and sig % _U(10) == _U(0):
        sig //= _U(10)
        count -= 1
    first = 1 if neg else 0
    if neg:
        out[0] = _MINUS
    for i in range(count - 1, -1, -1):  # digit i, after the point from digit 1 on
        out[first + i + (1 if i > 0 else 0)] = _ZERO + np.uint8(sig % _U(10))
        sig //= _U(10)
    n = first + count
    if count > 1:
        out[first + 1] = _POINT
        n += 1
    out[n] = ord("e")
    out[n + 1] = _MINUS
    out[n + 2] = _ZERO + np.uint8(-e // 10)
    out[n + 3] = _ZERO + np.uint8(-e % 10)
    return n + 4


@jit
def _integer(v, out):  # type: ignore[no-untyped-def]
    """str(int(v)) of an integral double |v| < 2**53 into ``out``; its length."""
    iv = np.int64(v)
    n = 0
    if iv < 0:
        out[0] = _MINUS
        n = 1
        iv = -iv
    start = n
    while True:
        out[n] = _ZERO + np.uint8(iv % 10)
        n += 1
        iv //= 10
        if iv == 0:
            break
    out[start:n] = out[start:n][::-1].copy()
    return n


@jit
def value_fields(values, bits, integer, fields):  # type: ignore[no-untyped-def]
    """Each value's repr (each integer column's str) into ``fields`` (C * N, WIDTH), column
    after column, from ``values`` (C, N) and their IEEE ``bits``; returns the lengths, -1
    where the value needs repr itself (an ``ok`` of False in ``record``'s arithmetic, nan,
    inf, magnitudes from FAST_MAX on or too small for ``_digits``), and how many do."""
    columns, n = values.shape
    lengths = np.full(columns * n, -1, dtype=np.int64)
    sign = _U(1) << _U(63)
    for c in range(columns):
        for i in range(n):
            v = values[c, i]
            row = c * n + i
            out = fields[row]
            if integer[c]:
                if abs(v) < EXACT_INT and v == math.floor(v):
                    lengths[row] = _integer(v, out)
                continue
            a = abs(v)
            if a == 0.0:
                neg = (bits[c, i] & sign) != _U(0)  # -0.0
                k = 0
                if neg:
                    out[0] = _MINUS
                    k = 1
                out[k] = _ZERO
                out[k + 1] = _POINT
                out[k + 2] = _ZERO
                lengths[row] = k + 3
            elif a < FAST_MAX:  # nan fails it
                digits, e, ok = _digits(a, bits[c, i] & ~sign)
                if ok and e >= -4:
                    lengths[row] = _positional(v < 0.0, digits, e, out)
                elif ok and e > -100:
                    lengths[row] = _exponent(v < 0.0, digits, e, out)
    slow = 0
    for row in range(columns * n):
        slow += lengths[row] < 0
    return lengths, slow


@jit
def tick_rows(stamp, heads, head_len, values, bits, integer, fields, before, mode_texts, mode_len, mode, out):  # type: ignore[no-untyped-def]
    """``value_fields``, then (no value needing repr) ``assemble``: (bytes written, lengths),
    or (-1, lengths) with the values for repr to fill in before ``assemble``."""
    lengths, slow = value_fields(values, bits, integer, fields)
    if slow:
        return -1, lengths
    return assemble(stamp, heads, head_len, fields, lengths, before, mode_texts, mode_len, mode, out), lengths


@jit
def assemble(stamp, heads, head_len, fields, lengths, before, mode_texts, mode_len, mode, out):  # type: ignore[no-untyped-def]
    """A tick's rows into ``out``: per robot i, ``stamp`` (the time's text), its head
    ``heads[i]`` (robot and target), the first ``before`` columns' fields, its mode's text,
    the other columns' fields, joined by commas, then a newline; returns the bytes written."""
    n = heads.shape[0]
    columns = lengths.shape[0] // max(n, 1)
    at = 0
    for i in range(n):
        for b in stamp:
            out[at] = b
            at += 1
        out[at] = _COMMA
        at += 1
        for j in range(head_len[i]):
            out[at] = heads[i, j]
            at += 1
        for c in range(columns):
            if c == before:
                out[at] = _COMMA
                at += 1
                for j in range(mode_len[mode[i]]):
                    out[at] = mode_texts[mode[i], j]
                    at += 1
            row = c * n + i
            out[at] = _COMMA
            at += 1
            for j in range(lengths[row]):
                out[at] = fields[row, j]
                at += 1
        if columns == before:
            out[at] = _COMMA
            at += 1
            for j in range(mode_len[mode[i]]):
                out[at] = mode_texts[mode[i], j]
                at += 1
        out[at] = _NEWLINE
        at += 1
    return at
