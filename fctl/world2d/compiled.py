"""The numba twin of ``fctl.world2d.cast.first_hits``: each ray walks the grid cells it
crosses (Amanatides and Woo's traversal) and stops at the first cell past which nothing can be
nearer than its best hit, so a ray costs the cells it crosses and what they hold. A group with
a bounding disc (a robot) is skipped when the ray passes outside it, before its primitives.

A layer of robots is cast in bundles (``Binned.bundle``): a few rays in a row (four of a fan)
take the groups binned in the cells of their joint bounding box once, keep those whose discs
meet the box, and each ray tests those against its own segment. In a dense swarm that is half
the cost of walking: a fan's neighbouring rays cross mostly the same cells, and a walk pays for
each cell's lookup again. The box's cells hold every cell a ray of the bundle crosses, as the
reference's boxes do, so the least hit is the same; a bundle whose box would hold many more
cells than its rays cross (rays far apart) or whose rays are of different members walks.

Serial on purpose: numba's ``parallel=True`` woke its worker threads at every call, ~8 ms a
call on this shared 2-core machine whatever the ray count (a 3-robot tick: 64 rays in 8 ms), and
gave no steady gain at 160,000 rays under other jobs' load (bench/README.md, "Swarm scaling").
One loop per layer over every ray keeps the layer's arrays out of the inner loop.

Imported only when numba is (``fctl.world2d.world`` asks ``available``). The hit arithmetic
is ``fctl.world2d.cast``'s, operation for operation (no fast-math, so no fused multiply-adds),
and the least hit does not depend on which cells were looked in, so both give the same bits.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# error_model="numpy": a division by zero gives inf or nan as in the numpy reference, not an exception.
jit = njit(cache=True, nogil=True, error_model="numpy")
# The walk and the hit tests inlined into the layer's loop: a call passing 19 arrays per ray per
# layer cost more than the walk itself.
inline = njit(cache=True, nogil=True, error_model="numpy", inline="always")
# A bundle's rays share the groups of their joint box while it holds at most this many cells
# per cell their walks cross (about): past that (rays far apart, or long and crossing each
# other), each ray walks its own cells.
BOX_CELLS = 2


@inline
def _edge(sx, sy, dx, dy, ax, ay, bx, by, two_sided):  # type: ignore[no-untyped-def]
    ex = bx - ax
    ey = by - ay
    denom = dx * ey - dy * ex
    if not (denom < 0.0 or (two_sided and denom != 0.0)):
        return math.inf
    qx = ax - sx
    qy = ay - sy
    t = (qx * ey - qy * ex) / denom
    u = (qx * dy - qy * dx) / denom
    if t >= 0.0 and t <= 1.0 and u >= 0.0 and u <= 1.0:
        return t
    return math.inf


@inline
def _circle(sx, sy, dx, dy, cx, cy, r):  # type: ignore[no-untyped-def]
    fx = sx - cx
    fy = sy - cy
    a = dx * dx + dy * dy
    b = fx * dx + fy * dy
    c = fx * fx + fy * fy - r * r
    disc = b * b - a * c
    if not (c > 0.0 and disc >= 0.0):
        return math.inf
    t = (-b - math.sqrt(max(disc, 0.0))) / a
    if t >= 0.0 and t <= 1.0:
        return t
    return math.inf


@inline
def _outside(sx, sy, dx, dy, inv, cx, cy, r):  # type: ignore[no-untyped-def]
    """Whether the ray, of inverse squared length ``inv``, passes farther than ``r`` from
    (cx, cy) (r = inf: never). A cull only: a disc is grown by the grid's pad, far more than
    the rounding of this test, so it never drops a primitive the ray hits."""
    if r == math.inf:
        return False
    fx = cx - sx
    fy = cy - sy
    w = min(max((fx * dx + fy * dy) * inv, 0.0), 1.0)
    gx = fx - w * dx
    gy = fy - w * dy
    return gx * gx + gy * gy > r * r


@inline
def _group(sx, sy, dx, dy, g, best_t, best_b, spans, edges, edge_body, two_sided, circles, circle_body):  # type: ignore[no-untyped-def]
    """A ray's least (t, body) over group ``g``'s edges and circles and its hit so far (ties to
    the lower body id, so the order groups are visited in does not change it)."""
    for k in range(spans[g, 0], spans[g, 1]):
        t = _edge(sx, sy, dx, dy, edges[k, 0], edges[k, 1], edges[k, 2], edges[k, 3], two_sided[k])
        if t < best_t or (t == best_t and edge_body[k] < best_b):
            best_t = t
            best_b = edge_body[k]
    for k in range(spans[g, 2], spans[g, 3]):
        t = _circle(sx, sy, dx, dy, circles[k, 0], circles[k, 1], circles[k, 2])
        if t < best_t or (t == best_t and circle_body[k] < best_b):
            best_t = t
            best_b = circle_body[k]
    return best_t, best_b


@inline
def _walk(sx, sy, ex, ey, best_t, best_b, member, shift, owner, disc, cell, mask, stride, start, items, spans, edges, edge_body, two_sided, circles, circle_body):  # type: ignore[no-untyped-def]
    dx = ex - sx
    dy = ey - sy
    ix = np.int64(math.floor(sx / cell))
    iy = np.int64(math.floor(sy / cell))
    last_x = np.int64(math.floor(ex / cell))
    last_y = np.int64(math.floor(ey / cell))
    step_x = 1 if dx > 0.0 else -1
    step_y = 1 if dy > 0.0 else -1
    next_x = math.inf
    delta_x = math.inf
    if dx != 0.0:
        next_x = (((ix + 1) if dx > 0.0 else ix) * cell - sx) / dx
        delta_x = cell / abs(dx)
    next_y = math.inf
    delta_y = math.inf
    if dy != 0.0:
        next_y = (((iy + 1) if dy > 0.0 else iy) * cell - sy) / dy
        delta_y = cell / abs(dy)
    cells = abs(last_x - ix) + abs(last_y - iy) + 1
    inv = 1.0 / (dx * dx + dy * dy)
    for _ in range(cells):
        b = (ix + shift + iy * stride) & mask  # fctl.world2d.grid.bucket, the ray's member's cells
        for e in range(start[b], start[b + 1]):
            g = items[e]
            if owner[g] >= 0 and owner[g] != member:
                continue  # another member's robot (a stacked group's world): never seen
            if _outside(sx, sy, dx, dy, inv, disc[g, 0], disc[g, 1], disc[g, 2]):
                continue
            best_t, best_b = _group(sx, sy, dx, dy, g, best_t, best_b, spans, edges, edge_body, two_sided, circles, circle_body)
        leave = min(next_x, next_y)
        if best_t < leave:
            break  # every later cell lies beyond the best hit
        if next_x < next_y:
            ix += step_x
            next_x += delta_x
        else:
            iy += step_y
            next_y += delta_y
    return best_t, best_b


@inline
def _box(origins, ends, lo, hi):  # type: ignore[no-untyped-def]
    """The joint bounding box of rays ``lo``..``hi`` and the sum of their x and y extents
    (about the cells their walks would cross, times the cell size)."""
    xmin = ymin = math.inf
    xmax = ymax = -math.inf
    extent = 0.0
    for r in range(lo, hi):
        sx, sy, ex, ey = origins[r, 0], origins[r, 1], ends[r, 0], ends[r, 1]
        xmin, xmax = min(xmin, sx, ex), max(xmax, sx, ex)
        ymin, ymax = min(ymin, sy, ey), max(ymax, sy, ey)
        extent += abs(ex - sx) + abs(ey - sy)
    return xmin, ymin, xmax, ymax, extent


@inline
def _gather(xmin, ymin, xmax, ymax, cell, tag, member, shift, owner, disc, mask, stride, start, items, seen, near, discs):  # type: ignore[no-untyped-def]
    """The groups binned in the box's cells whose discs meet it, each once (``seen`` marks a
    group met by bundle ``tag``), into ``near`` and their discs into ``discs`` (side by side,
    read by every ray of the bundle); how many."""
    count = 0
    for iy in range(np.int64(math.floor(ymin / cell)), np.int64(math.floor(ymax / cell)) + 1):
        for ix in range(np.int64(math.floor(xmin / cell)), np.int64(math.floor(xmax / cell)) + 1):
            b = (ix + shift + iy * stride) & mask
            for e in range(start[b], start[b + 1]):
                g = items[e]
                if seen[g] == tag:
                    continue
                seen[g] = tag
                if owner[g] >= 0 and owner[g] != member:
                    continue
                cx, cy, r = disc[g, 0], disc[g, 1], disc[g, 2]
                if cx + r < xmin or cx - r > xmax or cy + r < ymin or cy - r > ymax:
                    continue  # the disc, grown by the grid's pad, lies off every ray of the bundle
                near[count] = g
                discs[count, 0] = cx
                discs[count, 1] = cy
                discs[count, 2] = r
                count += 1
    return count


@inline
def _test(sx, sy, ex, ey, best_t, best_b, near, count, discs, spans, edges, edge_body, two_sided, circles, circle_body):  # type: ignore[no-untyped-def]
    """The least hit of one ray over the groups ``near[:count]`` and its hit so far."""
    dx = ex - sx
    dy = ey - sy
    inv = 1.0 / (dx * dx + dy * dy)
    for j in range(count):
        g = near[j]
        if _outside(sx, sy, dx, dy, inv, discs[j, 0], discs[j, 1], discs[j, 2]):
            continue
        best_t, best_b = _group(sx, sy, dx, dy, g, best_t, best_b, spans, edges, edge_body, two_sided, circles, circle_body)
    return best_t, best_b


@inline
def _one_member(members, lo, hi):  # type: ignore[no-untyped-def]
    """Whether rays ``lo``..``hi`` are one member's: a bundle looks in that member's cells."""
    for r in range(lo + 1, hi):
        if members[r] != members[lo]:
            return False
    return True


@jit
def _layer(origins, ends, best_t, best_b, members, member_shift, owner, disc, cell, mask, stride, start, items, spans, edges, edge_body, two_sided, circles, circle_body, bundle):  # type: ignore[no-untyped-def]
    n = origins.shape[0]
    groups = disc.shape[0] if bundle > 1 else 0
    seen = np.full(groups, -1, dtype=np.int64)
    near = np.empty(groups, dtype=np.int64)
    discs = np.empty((groups, 3))
    for lo in range(0, n, bundle):
        hi = min(lo + bundle, n)
        count = -1  # -1: the rays walk their cells one by one
        if bundle > 1 and _one_member(members, lo, hi):
            xmin, ymin, xmax, ymax, extent = _box(origins, ends, lo, hi)
            area = (math.floor(xmax / cell) - math.floor(xmin / cell) + 1) * (math.floor(ymax / cell) - math.floor(ymin / cell) + 1)
            if area <= BOX_CELLS * (extent / cell + (hi - lo)):
                member = members[lo]
                count = _gather(xmin, ymin, xmax, ymax, cell, lo, member, member * member_shift, owner, disc, mask, stride, start, items, seen, near, discs)
        if count >= 0:
            for r in range(lo, hi):
                best_t[r], best_b[r] = _test(origins[r, 0], origins[r, 1], ends[r, 0], ends[r, 1], best_t[r], best_b[r], near, count, discs, spans, edges, edge_body, two_sided, circles, circle_body)
            continue
        for r in range(lo, hi):
            member = members[r]
            best_t[r], best_b[r] = _walk(origins[r, 0], origins[r, 1], ends[r, 0], ends[r, 1], best_t[r], best_b[r], member, member * member_shift, owner, disc, cell, mask, stride, start, items, spans, edges, edge_body, two_sided, circles, circle_body)


@jit
def first_hits(origins, ends, best_t, best_b, members, member_shifts, owners, discs, cells, masks, strides, starts, items, spans, edges, edge_bodies, two_sideds, circles, circle_bodies, bundles):  # type: ignore[no-untyped-def]
    """``cast.first_hits`` of the rays from ``origins`` (R, 2+) to ``ends`` (R, 2+) (their x and
    y; a ray's z is its layer's) over layers given as tuples of their arrays, one entry a layer,
    written into ``best_t`` and ``best_b`` (R,) (views of the cast's results: no array of
    170,000 rays made and copied a tick); the least hit over layers does not depend on their
    order (least t, then least body).

    ``members`` (R,): each ray's member of a stacked group's world (zeros for a run's own); a
    layer's ``owners`` give each of its groups' member (-1: every member's, as obstacles), and its
    ``member_shifts`` how far member m's cells are moved in its hash (0: not keyed)."""
    n = origins.shape[0]
    best_t[:] = math.inf
    best_b[:] = -1
    for m in range(len(cells)):
        _layer(origins, ends, best_t, best_b, members, member_shifts[m], owners[m], discs[m], cells[m], masks[m], strides[m], starts[m], items[m], spans[m], edges[m], edge_bodies[m], two_sideds[m], circles[m], circle_bodies[m], bundles[m])
    for r in range(n):
        if best_b[r] < 0:
            best_t[r] = 1.0


@jit
def bin_boxes(lo, hi, stride, mask, labels):  # type: ignore[no-untyped-def]
    """``fctl.world2d.grid.build``'s table of boxes covering the cells ``lo``..``hi`` (G, 2):
    its ``start`` and ``items``, entry for entry (a counting sort by bucket, stable as its
    argsort: group by group, each box's cells row by row)."""
    start = np.zeros(mask + 2, dtype=np.int64)
    for g in range(lo.shape[0]):
        for iy in range(lo[g, 1], hi[g, 1] + 1):
            for ix in range(lo[g, 0], hi[g, 0] + 1):
                start[((ix + iy * stride) & mask) + 1] += 1
    for b in range(mask + 1):
        start[b + 1] += start[b]
    fill = start[:-1].copy()
    items = np.empty(start[mask + 1], dtype=np.int64)
    for g in range(lo.shape[0]):
        for iy in range(lo[g, 1], hi[g, 1] + 1):
            for ix in range(lo[g, 0], hi[g, 0] + 1):
                b = (ix + iy * stride) & mask
                items[fill[b]] = labels[g]
                fill[b] += 1
    return start, items


@jit
def bin_discs(xy, radii, rows, pad, cell, members, max_entries):  # type: ignore[no-untyped-def]
    """``fctl.world2d.grid.build`` of the boxes of the discs of ``radii`` (G,) about
    ``xy[rows]`` (G of (N, 2)), labelled by ``rows``, with ``members`` (G,) or none (an empty
    array): its arithmetic without its temporaries, grid for grid. Returns the grid's stride,
    mask, member shift, start and items, and its entry count (nothing binned past
    ``max_entries``)."""
    g_count = rows.shape[0]
    lo = np.empty((g_count, 2), dtype=np.int64)
    hi = np.empty((g_count, 2), dtype=np.int64)
    total = 0
    for g in range(g_count):
        for a in range(2):
            centre = xy[rows[g], a]
            lo[g, a] = math.floor(((centre - radii[g]) - pad) / cell)
            hi[g, a] = math.floor(((centre + radii[g]) + pad) / cell)
        total += (hi[g, 0] - lo[g, 0] + 1) * (hi[g, 1] - lo[g, 1] + 1)
    empty = np.zeros(0, dtype=np.int64)
    if total > max_entries:
        return 1, 0, 0, empty, empty, total
    stride = 1
    if g_count:
        stride = (hi[:, 0].max() - lo[:, 0].min() + 1) | 1
    size = 16
    while size < 2 * total:
        size *= 2
    shift = 0
    if members.shape[0]:
        shift = (size // (members.max() + 1)) | 1
        for g in range(g_count):
            lo[g, 0] += members[g] * shift
            hi[g, 0] += members[g] * shift
    start, items = bin_boxes(lo, hi, stride, size - 1, rows)
    return stride, size - 1, shift, start, items, total


@jit
def pose_points(template, x, y, c, s, out):  # type: ignore[no-untyped-def]
    """``fctl.world2d.section.pose_shapes``' arithmetic: the points (x, y) of every row of
    ``template`` (K, 2P or 2P + 1: edges, or circles with their radius last, copied) turned by
    (c, s) and moved to (x, y) of every pose, robot-major into ``out`` (N * K, same columns);
    the same operations in the same order as its numpy."""
    k, columns = template.shape
    for i in range(x.shape[0]):
        for j in range(k):
            row = i * k + j
            for a in range(0, columns - 1, 2):
                px = template[j, a]
                py = template[j, a + 1]
                out[row, a] = x[i] + c[i] * px - s[i] * py
                out[row, a + 1] = y[i] + s[i] * px + c[i] * py
            if columns % 2:
                out[row, columns - 1] = template[j, columns - 1]


# What ``cast_scene`` did: cast every ray; nothing, the plan being for other ray heights (or
# another ray count); nothing, a ray not being horizontal; nothing, the robots' grid being too fine.
CAST, STALE, TILTED, TOO_FINE = 0, 1, 2, 3


@jit
def cast_scene(origins, ends, best_t, best_b, members, first_id, poses, p, c, s, heights, runs, kinds, tpl_edges, tpl_circles, edges, circles, edge_body, two_sided, circle_body, spans, disc, reach, reach_present, present, present_members, owner, pad, cell, max_entries, bundle, member_shift, s_owner, s_disc, s_cell, s_mask, s_stride, s_start, s_items, s_spans, s_edges, s_edge_body, s_two_sided, s_circles, s_circle_body, s_bundle):  # type: ignore[no-untyped-def]
    """A small team's whole cast in one call (``fctl.world2d.world``'s plan of it): the robots'
    footprints posed where ``poses`` (N, 3) put them, binned, and every ray cast through its
    run's layers, the obstacles' (the ``s_`` arrays, ``Binned.arrays``) and the robots'; the
    numbers of ``pose_points``, ``bin_discs`` and ``first_hits`` height by height, in the same
    calls, each body hit numbered from ``first_id``. Returns one of ``CAST``, ``STALE``, ``TILTED``, ``TOO_FINE`` (all but the first
    write nothing into ``best_t`` and ``best_b``).

    ``heights`` (R,): the ray heights the plan was made for, ``runs`` (K, 4) its runs of one
    height: first and last ray, whether they meet the obstacles, the robots. ``p``, ``c``, ``s``:
    the poses of each kind's robots, kind after kind, and the cosines and sines of their yaws
    (numpy's); ``kinds`` (k, 8): each kind's template edges and circles (first, last), rows of
    ``p`` (first, last), and first posed edge and circle. ``edges``, ``circles``, ``disc`` are
    written over."""
    n = origins.shape[0]
    for r in range(n):
        if origins[r, 2] != ends[r, 2]:
            return TILTED
    if heights.shape[0] != n:
        return STALE
    for r in range(n):
        if origins[r, 2] != heights[r]:
            return STALE
    for k in range(kinds.shape[0]):
        te0, te1, tc0, tc1, j0, j1, oe, oc = kinds[k]
        count = j1 - j0
        pose_points(tpl_edges[te0:te1], p[j0:j1, 0], p[j0:j1, 1], c[j0:j1], s[j0:j1], edges[oe : oe + count * (te1 - te0)])
        pose_points(tpl_circles[tc0:tc1], p[j0:j1, 0], p[j0:j1, 1], c[j0:j1], s[j0:j1], circles[oc : oc + count * (tc1 - tc0)])
    for i in range(reach.shape[0]):
        disc[i, 0] = poses[i, 0]
        disc[i, 1] = poses[i, 1]
        disc[i, 2] = reach[i] + pad
    stride, mask, shift, start, items, total = bin_discs(poses, reach_present, present, pad, cell, present_members, max_entries)
    if total > max_entries:
        return TOO_FINE
    best_t[:] = math.inf
    best_b[:] = -1
    for k in range(runs.shape[0]):
        lo, hi = runs[k, 0], runs[k, 1]
        if runs[k, 2]:
            _layer(origins[lo:hi], ends[lo:hi], best_t[lo:hi], best_b[lo:hi], members[lo:hi], member_shift, s_owner, s_disc, s_cell, s_mask, s_stride, s_start, s_items, s_spans, s_edges, s_edge_body, s_two_sided, s_circles, s_circle_body, s_bundle)
        if runs[k, 3]:
            _layer(origins[lo:hi], ends[lo:hi], best_t[lo:hi], best_b[lo:hi], members[lo:hi], shift, owner, disc, cell, mask, stride, start, items, spans, edges, edge_body, two_sided, circles, circle_body, bundle)
    for r in range(n):
        if best_b[r] < 0:
            best_t[r] = 1.0
        else:
            best_b[r] += first_id
    return CAST
