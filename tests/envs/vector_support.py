"""What the batched environments' tests share: short episodes and exact comparison."""

from __future__ import annotations

from typing import Any

import numpy as np

from fctl.envs import EnvConfig

SHORT = EnvConfig(max_ticks=7)  # episodes of 7 steps: several autoresets in a few dozen steps


def same(a: Any, b: Any) -> bool:
    """Exact equality through dicts, tuples and arrays (arrays: same dtype, shape and bits)."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (tuple, list)):
        return type(a) is type(b) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        if not (isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape):
            return False
        if a.dtype == object:
            return all(same(x, y) for x, y in zip(a, b, strict=True))
        return a.tobytes() == b.tobytes()
    return type(a) is type(b) and a == b
