"""The broad phase: a uniform grid of square cells, stored as a spatial hash.

A cell (ix, iy) covers [ix c, (ix + 1) c) x [iy c, (iy + 1) c); its bucket is the linear hash
(ix + iy * stride) mod buckets, so the grid has no bounds (robots may drive anywhere) and its
memory follows what is binned, not the area. Buckets list *groups* (a static obstacle's edge, or
one robot); several cells may share a bucket, which only adds candidates that the exact test then
rejects. A ray visits the cells it crosses (``fctl.world2d.cast``), so its cost follows the cells
crossed and what is in them, not the number of bodies.

The hash is linear, not a scrambling one, for the memory a ray reads: the cells it walks along a
row are neighbouring buckets, and the rows of a window of the plane (buckets / stride rows high)
are apart. The stride is the width in cells of what is binned, made odd (so no power of two
divides it and every row has buckets of its own before the table wraps). A scrambling hash put
each cell of a walk in another cache line; its lookups were about half of a 10,000-robot cast.

Typical use::

    grid = build(boxes, cell=0.5)              # boxes (G, 4): each group's xmin, ymin, xmax, ymax
    grid.start[b], grid.start[b + 1]           # bucket b's slice of grid.items
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType

import numpy as np
from numpy.typing import NDArray

from fctl.geometry import FloatArray

# Every group is binned into the cells within PAD of it: a hit on a cell's border is then
# found from either side, whatever the rounding of the cell walk.
PAD = 1e-6
MAX_ENTRIES = 1 << 26  # cells times groups: beyond this a cell size is far too small


@dataclass(frozen=True)
class Grid:
    """Cells of side ``cell``; bucket b lists the groups ``items[start[b]:start[b + 1]]``."""

    cell: float
    mask: int  # buckets - 1, a power of two minus one
    stride: int  # the bucket of cell (ix, iy + 1) is that of (ix + stride, iy)
    start: NDArray[np.int64]
    items: NDArray[np.int64]
    # A stacked group's robots (``build``'s ``members``): member m's cells are hashed as if
    # moved ``m * member_shift`` cells along x, so that each member's robots fill buckets of
    # their own and a ray looks mostly at its member's. 0: one run's grid.
    member_shift: int = 0


def bucket(ix: NDArray[np.int64], iy: NDArray[np.int64], stride: int, mask: int) -> NDArray[np.int64]:
    """The bucket of cells (ix, iy); ``fctl.world2d.compiled`` hashes the same way."""
    return (ix + iy * stride) & mask


def build(
    boxes: FloatArray,
    cell: float,
    segments: FloatArray | None = None,
    labels: NDArray[np.int64] | None = None,
    compiled: ModuleType | None = None,
    members: NDArray[np.int64] | None = None,
) -> Grid:
    """Bin groups by their bounding boxes (G, 4); a group with a row of ``segments`` (G, 4),
    a single straight edge, only into the cells the edge passes through (a long diagonal wall
    would otherwise fill its whole bounding box); rows of NaN are groups of another kind. The
    items are the groups' indices, or their ``labels`` (G,). ``compiled``
    (``fctl.world2d.compiled``) fills the table of boxes without segments in one loop: the same
    grid, array for array. ``members`` (G,): each group's member of a stacked group of runs
    (``Grid.member_shift``)."""
    if not cell > 0.0:
        raise ValueError(f"cell size must be positive, got {cell}")
    lo = np.floor((boxes[:, :2] - PAD) / cell).astype(np.int64)
    hi = np.floor((boxes[:, 2:] + PAD) / cell).astype(np.int64)
    nx, ny = hi[:, 0] - lo[:, 0] + 1, hi[:, 1] - lo[:, 1] + 1
    counts = nx * ny
    total = int(counts.sum())
    if total > MAX_ENTRIES:
        raise ValueError(f"{total} grid entries at cell size {cell}: too fine a grid")
    stride, size = _table(lo, hi, total)
    shift = 0
    if members is not None and segments is not None:
        raise ValueError("members are robots' groups, binned by their boxes: give no segments with them")
    if members is not None and len(members):
        shift = (size // (int(members.max()) + 1)) | 1  # the members spread over the table
        lo[:, 0] += members * shift
        hi[:, 0] += members * shift
    names = np.arange(len(boxes), dtype=np.int64) if labels is None else labels
    if compiled is not None and segments is None:
        start, items = compiled.bin_boxes(lo, hi, stride, size - 1, names)
        return Grid(cell=cell, mask=size - 1, stride=stride, start=start, items=items, member_shift=shift)
    group = np.repeat(np.arange(len(boxes), dtype=np.int64), counts)
    k = np.arange(total, dtype=np.int64) - np.repeat(np.cumsum(counts) - counts, counts)
    ix = lo[group, 0] + k % nx[group]
    iy = lo[group, 1] + k // nx[group]
    if segments is not None and total:
        seg = segments[group]
        keep = np.isnan(seg[:, 0]) | _crosses(seg, ix, iy, cell)
        group, ix, iy = group[keep], ix[keep], iy[keep]
    b = bucket(ix, iy, stride, size - 1)
    order = np.argsort(b, kind="stable")
    start = np.zeros(size + 1, dtype=np.int64)
    np.cumsum(np.bincount(b, minlength=size), out=start[1:])
    return Grid(cell=cell, mask=size - 1, stride=stride, start=start, items=names[group[order]], member_shift=shift)


def build_discs(
    xy: FloatArray,
    radii: FloatArray,
    rows: NDArray[np.int64],
    cell: float,
    compiled: ModuleType,
    members: NDArray[np.int64] | None = None,
) -> Grid:
    """``build`` of the boxes of the discs of ``radii`` (G,) about ``xy[rows]`` (robots where
    they stand), labelled by ``rows``, in one compiled call: the same grid, array for array,
    without a tick's temporaries of (G, 4) boxes and cell ranges."""
    if not cell > 0.0:
        raise ValueError(f"cell size must be positive, got {cell}")
    no_members = np.zeros(0, dtype=np.int64)
    stride, mask, shift, start, items, total = compiled.bin_discs(xy, radii, rows, PAD, cell, no_members if members is None else members, MAX_ENTRIES)
    if total > MAX_ENTRIES:
        raise ValueError(f"{total} grid entries at cell size {cell}: too fine a grid")
    return Grid(cell=cell, mask=int(mask), stride=int(stride), start=start, items=items, member_shift=int(shift))


def _table(lo: NDArray[np.int64], hi: NDArray[np.int64], entries: int) -> tuple[int, int]:
    """The stride (odd, at least the width of the cell ranges ``lo``..``hi`` (G, 2)) and the
    bucket count (a power of two, at least two an entry: a bigger table bought nothing)."""
    stride = (int(hi[:, 0].max() - lo[:, 0].min()) + 1) | 1 if len(lo) else 1
    size = 16
    while size < 2 * entries:
        size *= 2
    return stride, size


def _crosses(seg: FloatArray, ix: NDArray[np.int64], iy: NDArray[np.int64], cell: float) -> NDArray[np.bool_]:
    """Whether each segment (P, 4) meets its cell, grown by PAD (a clipped parameter range)."""
    x0, y0 = seg[:, 0], seg[:, 1]
    dx, dy = seg[:, 2] - x0, seg[:, 3] - y0
    t0 = np.zeros(len(seg))
    t1 = np.ones(len(seg))
    for d, p, low in ((dx, x0, ix * cell - PAD), (dy, y0, iy * cell - PAD)):
        high = low + cell + 2 * PAD
        with np.errstate(divide="ignore", invalid="ignore"):
            a = (low - p) / d
            b = (high - p) / d
        flat = d == 0.0
        inside = (p >= low) & (p <= high)
        t0 = np.where(flat, np.where(inside, t0, 2.0), np.maximum(t0, np.minimum(a, b)))
        t1 = np.where(flat, t1, np.minimum(t1, np.maximum(a, b)))
    return t0 <= t1
