"""The compiled twins (numba). Each names the numpy function it reproduces bit for bit.

Each twin is a compiled kernel that writes into output arrays it is given (``_name``) and a
Python function that allocates them (``name``): a compiled function that returns arrays calls
back into Python to build them, and an interrupt (Ctrl-C) landing in that callback would come
out as a SystemError from inside numba instead of a KeyboardInterrupt at the next line.

Rules that keep them exact (``fctl.fast``'s docstring says why they must be):
- one loop over robots doing, per element, the operations the numpy original does, in its order
  and with its parenthesisation (``a * b * c`` is ``(a * b) * c`` in both);
- ``np.maximum``/``np.minimum``/``np.where`` spelled out as the comparisons numpy makes, so NaN
  and signed zeros come out the same;
- no arctan2, exp, log or arcsin here (numpy's SIMD versions differ from the C library's): the
  callers compute those with numpy between two twins; the one exception is a value only compared
  with a threshold, where the C library's lies further from it than the two can differ (the
  contour's turns: ``TURN_MARGIN``), else the numpy route decides;
- no fast-math, no reductions over more than one element in a different order.

Scalar-or-per-robot parameters are passed as arrays already broadcast to the robots' shape by
the caller (built once, not per tick).
"""

from __future__ import annotations

import math

import numpy as np

from fctl.controllers.saturate import HUGE_COMMAND
from fctl.fast.compiler import jit
from fctl.fast.layout import QUIET, QUIET_OBSTACLE_BELOW, QUIET_ROBOT_BELOW

PI = math.pi
TWO_PI = 2.0 * math.pi
EPS = float(np.finfo(np.float64).eps)  # np.sinc's stand-in for x = 0


@jit
def _maximum(a: float, b: float) -> float:
    # numpy's maximum: NaN propagates, a tie returns the first operand.
    if a >= b or a != a:
        return a
    return b


@jit
def _minimum(a: float, b: float) -> float:
    if a <= b or a != a:
        return a
    return b


@jit
def _mod(a: float, b: float) -> float:
    # numpy's remainder for floats (npy_divmod): the sign of the divisor.
    m = np.fmod(a, b)  # exact in any correct implementation (numba has no math.fmod)
    if m != 0.0:
        if (b < 0.0) != (m < 0.0):
            m += b
    else:
        m = math.copysign(0.0, b)
    return m


@jit
def _wrap(a: float) -> float:
    # fctl.geometry.wrap: pi - mod(pi - a, 2 pi)
    return PI - _mod(PI - a, TWO_PI)


@jit
def _wrap_array(a, out):  # type: ignore[no-untyped-def]
    for i in range(a.shape[0]):
        out[i] = _wrap(a[i])


def wrap(a):  # type: ignore[no-untyped-def]
    """fctl.geometry.wrap over a 1-D array."""
    out = np.empty_like(a)
    _wrap_array(a, out)
    return out


# -- fctl.geometry.relative_state, around numpy's arctan2 -----------------------------------------
@jit
def _relative_first(poses, targets, dx, dy, d, gamma):  # type: ignore[no-untyped-def]
    n = targets.shape[0]
    for i in range(n):
        j = targets[i] if targets[i] >= 0 else i
        dx[i] = poses[j, 0] - poses[i, 0]
        dy[i] = poses[j, 1] - poses[i, 1]
        if targets[i] >= 0:
            d[i] = math.hypot(dx[i], dy[i])
            gamma[i] = _wrap(poses[i, 2] - poses[j, 2])
        else:
            d[i] = 0.0
            gamma[i] = 0.0


def relative_first(poses, targets):  # type: ignore[no-untyped-def]
    """dx, dy (for numpy's arctan2), and the masked d and gamma."""
    n = targets.shape[0]
    dx, dy, d, gamma = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    _relative_first(poses, targets, dx, dy, d, gamma)
    return dx, dy, d, gamma


@jit
def _relative_bearing(heading_to, poses, targets, beta):  # type: ignore[no-untyped-def]
    n = targets.shape[0]
    for i in range(n):
        beta[i] = _wrap(heading_to[i] - poses[i, 2]) if targets[i] >= 0 else 0.0


def relative_bearing(heading_to, poses, targets):  # type: ignore[no-untyped-def]
    """beta = wrap(arctan2(dy, dx) - theta), 0 for robots without a target."""
    beta = np.empty(targets.shape[0])
    _relative_bearing(heading_to, poses, targets, beta)
    return beta


# -- fctl.sensing.neighbour ------------------------------------------------------------------------
@jit
def _neighbour_visible(has, d_s, beta_s, rng, half_fov, out):  # type: ignore[no-untyped-def]
    n = has.shape[0]
    for i in range(n):
        out[i] = has[i] and d_s[i] <= rng[i] and abs(beta_s[i]) <= half_fov[i]


def neighbour_visible(has, d_s, beta_s, rng, half_fov):  # type: ignore[no-untyped-def]
    out = np.empty(has.shape[0], dtype=np.bool_)
    _neighbour_visible(has, d_s, beta_s, rng, half_fov, out)
    return out


@jit
def _neighbour_visible_los(has, d_s, beta_s, rng, half_fov, followers, los_uid, robot_uids, targets, out):  # type: ignore[no-untyped-def]
    _neighbour_visible(has, d_s, beta_s, rng, half_fov, out)
    # only followers have a target (and may be visible): each sight line must reach its target
    for q in range(followers.shape[0]):
        i = followers[q]
        out[i] = out[i] and los_uid[q] == robot_uids[targets[i]]


def neighbour_visible_los(has, d_s, beta_s, rng, half_fov, followers, los_uid, robot_uids, targets):  # type: ignore[no-untyped-def]
    """neighbour_visible, and each follower's line of sight reaching its target's body."""
    out = np.empty(has.shape[0], dtype=np.bool_)
    _neighbour_visible_los(has, d_s, beta_s, rng, half_fov, followers, los_uid, robot_uids, targets, out)
    return out


@jit
def _neighbour_clean(ok, has, d, beta, gamma, bias_d, bias_beta, prev_d, prev_beta, prev_gamma, prev_ever, md, mb, mg, lost, ever):  # type: ignore[no-untyped-def]
    n = ok.shape[0]
    for i in range(n):
        if ok[i]:
            md[i] = _maximum(d[i] + bias_d[i], 0.0)
            mb[i] = _wrap(beta[i] + bias_beta[i])
            mg[i] = _wrap(gamma[i])
        else:
            md[i] = prev_d[i]
            mb[i] = prev_beta[i]
            mg[i] = prev_gamma[i]
        lost[i] = has[i] and not ok[i]
        ever[i] = prev_ever[i] or ok[i]


def neighbour_clean(ok, has, d, beta, gamma, bias_d, bias_beta, prev_d, prev_beta, prev_gamma, prev_ever):  # type: ignore[no-untyped-def]
    """NeighbourSensorModel.update's clean-sensor reading (no noise, no faults)."""
    n = ok.shape[0]
    md, mb, mg = np.empty(n), np.empty(n), np.empty(n)
    lost, ever = np.empty(n, dtype=np.bool_), np.empty(n, dtype=np.bool_)
    _neighbour_clean(ok, has, d, beta, gamma, bias_d, bias_beta, prev_d, prev_beta, prev_gamma, prev_ever, md, mb, mg, lost, ever)
    return md, mb, mg, lost, ever


@jit
def _neighbour_noisy(visible, has, d, beta, gamma, bias_d, bias_beta, z, sigma, prev_d, prev_beta, prev_gamma, prev_ever, md, mb, mg, lost, ever):  # type: ignore[no-untyped-def]
    n = has.shape[0]
    for i in range(n):
        ok = visible[i] and has[i]
        if ok:
            md[i] = _maximum((d[i] + bias_d[i]) + z[i, 0] * sigma[i, 0], 0.0)
            mb[i] = _wrap((beta[i] + bias_beta[i]) + z[i, 1] * sigma[i, 1])
            mg[i] = _wrap(gamma[i] + z[i, 2] * sigma[i, 2])
        else:
            md[i] = prev_d[i]
            mb[i] = prev_beta[i]
            mg[i] = prev_gamma[i]
        lost[i] = has[i] and not ok
        ever[i] = prev_ever[i] or ok


def neighbour_noisy(visible, has, d, beta, gamma, bias_d, bias_beta, z, sigma, prev_d, prev_beta, prev_gamma, prev_ever):  # type: ignore[no-untyped-def]
    """NeighbourSensorModel.update's noisy reading without faults: ``z`` the (N, 3) standard
    normal draws of this sample (drawn by numpy), ``sigma`` (N, 3)."""
    n = has.shape[0]
    md, mb, mg = np.empty(n), np.empty(n), np.empty(n)
    lost, ever = np.empty(n, dtype=np.bool_), np.empty(n, dtype=np.bool_)
    _neighbour_noisy(visible, has, d, beta, gamma, bias_d, bias_beta, z, sigma, prev_d, prev_beta, prev_gamma, prev_ever, md, mb, mg, lost, ever)
    return md, mb, mg, lost, ever


@jit
def _sight_line(pose, tx, ty, mount_x, exit_radius, height, mounted, start, end):  # type: ignore[no-untyped-def]
    c = math.cos(pose[2])
    s = math.sin(pose[2])
    if mounted:
        ox = pose[0] + mount_x * c
        oy = pose[1] + mount_x * s
    else:
        ox = pose[0]
        oy = pose[1]
    ddx = tx - ox
    ddy = ty - oy
    dist = _maximum(math.hypot(ddx, ddy), 1e-9)
    ux = ddx / dist
    uy = ddy / dist
    if mounted:
        along = mount_x * (c * ux + s * uy)
        reach = along * along - mount_x**2 + exit_radius**2
        exit_at = _maximum(-along + math.sqrt(_maximum(reach, 0.0)), 0.0)
    else:
        exit_at = exit_radius
    offset = _minimum(exit_at, 0.5 * dist)
    start[0] = ox + ux * offset
    start[1] = oy + uy * offset
    start[2] = height
    end[0] = tx
    end[1] = ty
    end[2] = height


@jit
def _sight_lines(poses, points, mount_x, exit_radius, height, mounted, starts, ends):  # type: ignore[no-untyped-def]
    for i in range(poses.shape[0]):
        _sight_line(poses[i], points[i, 0], points[i, 1], mount_x[i], exit_radius[i], height[i], mounted, starts[i], ends[i])


def sight_lines(poses, points, mount_x, exit_radius, height, mounted):  # type: ignore[no-untyped-def]
    """fctl.sensing.neighbour.sight_lines; per-robot arrays, ``mounted`` = any mount_x != 0."""
    n = poses.shape[0]
    starts, ends = np.empty((n, 3)), np.empty((n, 3))
    _sight_lines(poses, points, mount_x, exit_radius, height, mounted, starts, ends)
    return starts, ends


@jit
def _follower_sight_lines(poses, followers, targets, mount_x, exit_radius, height, mounted, starts, ends):  # type: ignore[no-untyped-def]
    for i in range(followers.shape[0]):
        j = targets[followers[i]]
        _sight_line(poses[followers[i]], poses[j, 0], poses[j, 1], mount_x[i], exit_radius[i], height[i], mounted, starts[i], ends[i])


def follower_sight_lines(poses, followers, targets, mount_x, exit_radius, height, mounted, out=None):  # type: ignore[no-untyped-def]
    """sight_lines(poses[followers], poses[targets[followers], :2], ...): the followers'
    geometry (mount_x, exit_radius, height) as arrays over the followers; written into ``out``
    (two (followers, 3) arrays) when given."""
    m = followers.shape[0]
    starts, ends = (np.empty((m, 3)), np.empty((m, 3))) if out is None else out
    _follower_sight_lines(poses, followers, targets, mount_x, exit_radius, height, mounted, starts, ends)
    return starts, ends


# -- fctl.sensing.obstacle -------------------------------------------------------------------------
@jit
def _obstacle_rays(poses, angles, mount_x, start_offset, reach, height, mounted, starts, ends):  # type: ignore[no-untyped-def]
    n = poses.shape[0]
    r = angles.shape[0]
    for i in range(n):
        ox = poses[i, 0]
        oy = poses[i, 1]
        if mounted:
            ox = ox + mount_x[i] * math.cos(poses[i, 2])
            oy = oy + mount_x[i] * math.sin(poses[i, 2])
        for k in range(r):
            world = poses[i, 2] + angles[k]
            c = math.cos(world)
            s = math.sin(world)
            row = i * r + k
            starts[row, 0] = ox + start_offset[i, k] * c
            starts[row, 1] = oy + start_offset[i, k] * s
            starts[row, 2] = height[i]
            ends[row, 0] = ox + reach[i] * c
            ends[row, 1] = oy + reach[i] * s
            ends[row, 2] = height[i]


def obstacle_rays(poses, angles, mount_x, start_offset, reach, height, mounted, out=None):  # type: ignore[no-untyped-def]
    """ObstacleSensorModel.rays: (N * R, 3) starts and ends; start_offset (N, R), the rest (N,);
    written into ``out``'s two arrays where given."""
    m = poses.shape[0] * angles.shape[0]
    starts, ends = (np.empty((m, 3)), np.empty((m, 3))) if out is None else out
    _obstacle_rays(poses, angles, mount_x, start_offset, reach, height, mounted, starts, ends)
    return starts, ends


@jit
def request_rays(poses, angles, mount_x, start_offset, reach, height, mounted, followers, targets, nb_mount_x, exit_radius, nb_height, nb_mounted, starts, ends, sight_starts, sight_ends):  # type: ignore[no-untyped-def]
    """The paper's two sensors' rays of one tick in one call (TickKernel's planned request):
    obstacle_rays into ``starts``/``ends``, then follower_sight_lines into ``sight_starts``/``sight_ends``."""
    _obstacle_rays(poses, angles, mount_x, start_offset, reach, height, mounted, starts, ends)
    _follower_sight_lines(poses, followers, targets, nb_mount_x, exit_radius, nb_height, nb_mounted, sight_starts, sight_ends)


@jit
def _obstacle_hits(uid, frac, is_robot, start_offset, span, hit, ranges):  # type: ignore[no-untyped-def]
    n, r = start_offset.shape
    ignore = is_robot.shape[0] > 0
    for i in range(n):
        for k in range(r):
            u = uid[i * r + k]
            h = u >= 0
            if h and ignore and u < is_robot.shape[0]:  # ids past the table's end are no robots
                h = not is_robot[u]
            hit[i, k] = h
            ranges[i, k] = start_offset[i, k] + frac[i * r + k] * span[i, k]


def obstacle_hits(uid, frac, is_robot, start_offset, span):  # type: ignore[no-untyped-def]
    """Hit flags and raw ranges (N, R) of ObstacleSensorModel.update, before noise and faults.

    ``is_robot`` (indexed by body id; an id past its end is no robot) is empty when robots are seen.
    """
    hit, ranges = np.empty(start_offset.shape, dtype=np.bool_), np.empty(start_offset.shape)
    _obstacle_hits(uid, frac, is_robot, start_offset, span, hit, ranges)
    return hit, ranges


@jit
def _obstacle_clip(ranges, hit, start_offset, reach, out, nearest):  # type: ignore[no-untyped-def]
    n, r = ranges.shape
    for i in range(n):
        low = np.inf
        for k in range(r):
            if hit[i, k]:
                out[i, k] = _minimum(_maximum(ranges[i, k], start_offset[i, k]), reach[i, k])
                # np.min over where(hit, ranges, inf): a NaN range would win there too
                v = out[i, k]
                if v < low or v != v:
                    low = v
            else:
                out[i, k] = reach[i, k]
        nearest[i] = low


def obstacle_clip(ranges, hit, start_offset, reach):  # type: ignore[no-untyped-def]
    """Clipped ranges (the range where nothing hit) and each robot's nearest hit (inf: none)."""
    out, nearest = np.empty(ranges.shape), np.empty(ranges.shape[0])
    _obstacle_clip(ranges, hit, start_offset, reach, out, nearest)
    return out, nearest


@jit
def _obstacle_clean(uid, frac, is_robot, start_offset, span, reach, hit, raw, ranges, nearest):  # type: ignore[no-untyped-def]
    _obstacle_hits(uid, frac, is_robot, start_offset, span, hit, raw)
    _obstacle_clip(raw, hit, start_offset, reach, ranges, nearest)


def obstacle_clean(uid, frac, is_robot, start_offset, span, reach):  # type: ignore[no-untyped-def]
    """obstacle_hits then obstacle_clip, for a sensor without noise or faults: hit, ranges, nearest."""
    shape = start_offset.shape
    hit, raw, ranges, nearest = np.empty(shape, dtype=np.bool_), np.empty(shape), np.empty(shape), np.empty(shape[0])
    _obstacle_clean(uid, frac, is_robot, start_offset, span, reach, hit, raw, ranges, nearest)
    return hit, ranges, nearest


# -- fctl.sensing.contour.contour_alpha, around numpy's arctan2 --------------------------------------
# Five kernels with numpy's arctan2 between them: the robots that see something; their hit points
# and segments (the segments' headings: arctan2); the turns between neighbouring segments
# (np.angle(np.exp(1j * dh)): numpy's complex exp of (+-0 + i dh) is (cos dh, sin dh), its angle
# arctan2 of those); the runs, the crossing and the least-squares sums (the tangent: arctan2); the
# oriented tangent. Row i of the work arrays is robot rows[i]. numpy's sums over axis 1 below (at
# most 7 terms) add from +0.0, left to right.
CONTOUR_MAX_WINDOW = 2  # 2 * window + 2 terms: from 8 on, numpy sums pairwise, which is not spelled out here


@jit
def _contour_rows(hit, rows, seen):  # type: ignore[no-untyped-def]
    # hit.any(axis=1), and the robots that see something, in order: how many
    m = 0
    for i in range(hit.shape[0]):
        seen[i] = False
        for k in range(hit.shape[1]):
            if hit[i, k]:
                seen[i] = True
                break
        if seen[i]:
            rows[m] = i
            m += 1
    return m


@jit
def _contour_points(angles, ranges, rows, pts, seg):  # type: ignore[no-untyped-def]
    r = ranges.shape[1]
    px, py, sx, sy = pts[0], pts[1], seg[0], seg[1]
    c = np.empty(r)
    s = np.empty(r)
    for k in range(r):
        c[k] = math.cos(angles[k])
        s[k] = math.sin(angles[k])
    for i in range(rows.shape[0]):
        for k in range(r):
            px[i, k] = ranges[rows[i], k] * c[k]
            py[i, k] = ranges[rows[i], k] * s[k]
        for k in range(r - 1):
            sx[i, k] = px[i, k + 1] - px[i, k]
            sy[i, k] = py[i, k + 1] - py[i, k]


@jit
def _contour_turn(heading, ts, tc):  # type: ignore[no-untyped-def]
    m, segs = heading.shape
    for i in range(m):
        for k in range(segs - 1):
            dh = heading[i, k + 1] - heading[i, k]
            # 1j * dh is (0 * dh - 0) + (0 + dh) j; exp of a +-0 real part is exactly 1
            ts[i, k] = math.sin(0.0 + dh)
            tc[i, k] = math.cos(dh)


@jit
def _argmin(v):  # type: ignore[no-untyped-def]
    # np.argmin: the first minimum, or the first NaN
    best = 0
    for k in range(v.shape[0]):
        if v[k] != v[k]:
            return k
        if v[k] < v[best]:
            best = k
    return best


@jit
def _contour_row_fit(ranges, hit, row, px, py, joined, bent, window, label, cross, near, idx, w):  # type: ignore[no-untyped-def]
    # One robot's runs (``joined``: its neighbouring rays form a segment; ``bent[k - 1]``: the
    # turn at ray k exceeds the corner), the heading ray's crossing and the least-squares sums:
    # (centre, arctan2's two arguments, the mean, whether the fit had fewer than two points).
    r = ranges.shape[1]
    count = 0
    label[0] = 0
    for k in range(r - 1):
        brk = not joined[k]
        if k >= 1 and joined[k] and joined[k - 1] and bent[k - 1]:
            brk = True
        count += brk
        label[k + 1] = count
    for k in range(r):
        if not hit[row, k]:
            label[k] = -1
    # the heading ray's nearest crossing of a run's polyline
    for k in range(r - 1):
        ay = py[k]
        by = py[k + 1]
        cross[k] = np.inf
        if label[k] == label[k + 1] and label[k] >= 0 and ay * by <= 0.0 and ay != by:
            x = px[k] - ay * (px[k + 1] - px[k]) / (by - ay)
            if x > 0.0:
                cross[k] = x
    meets = False
    seg_k = 0
    if r > 1:
        seg_k = _argmin(cross)
        meets = math.isfinite(cross[seg_k])
    for k in range(r):
        near[k] = ranges[row, k] if hit[row, k] else np.inf
    c = seg_k if meets else _argmin(near)
    # the least-squares tangent over the centre's run within the window
    c_label = label[c]
    width = 2 * window + 2
    total = 0.0
    for j in range(width):
        idx[j] = min(max(c - window + j, 0), r - 1)
        use = label[idx[j]] == c_label and c_label >= 0
        if j > 0 and idx[j] == idx[j - 1]:
            use = False
        w[j] = 1.0 if use else 0.0
        total += w[j]
    cnt = _maximum(total, 1.0)
    mx = 0.0
    my = 0.0
    for j in range(width):
        mx += w[j] * px[idx[j]]
        my += w[j] * py[idx[j]]
    mx = mx / cnt
    my = my / cnt
    sxx = 0.0
    syy = 0.0
    sxy = 0.0
    for j in range(width):
        qx = px[idx[j]] - mx
        qy = py[idx[j]] - my
        sxx += w[j] * (qx * qx)
        syy += w[j] * (qy * qy)
        sxy += w[j] * qx * qy
    return c, 2.0 * sxy, sxx - syy, mx, my, total < 2


@jit
def _contour_scratch(r, window):  # type: ignore[no-untyped-def]
    # _contour_row_fit's work arrays: label, cross, near, idx, w
    width = 2 * window + 2
    return np.empty(r, dtype=np.int64), np.empty(max(r - 1, 0)), np.empty(r), np.empty(width, dtype=np.int64), np.empty(width)


@jit
def _contour_fit(ranges, hit, rows, m, pts, seg, turn, gap, corner, window, centre, fit, single):  # type: ignore[no-untyped-def]
    r = ranges.shape[1]
    px, py, sx, sy = pts[0], pts[1], seg[0], seg[1]
    label, cross, near, idx, w = _contour_scratch(r, window)
    joined = np.empty(max(r - 1, 0), dtype=np.bool_)
    bent = np.empty(max(r - 2, 0), dtype=np.bool_)
    for i in range(m):
        row = rows[i]
        # _runs: a run breaks where two neighbours do not both hit, lie apart or bend
        for k in range(r - 1):
            seg_len = math.sqrt(sx[i, k] * sx[i, k] + sy[i, k] * sy[i, k])
            joined[k] = hit[row, k + 1] and hit[row, k] and seg_len <= gap
        for k in range(r - 2):
            bent[k] = abs(turn[i, k]) > corner
        c, f0, f1, mx, my, one = _contour_row_fit(ranges, hit, row, px[i], py[i], joined, bent, window, label, cross, near, idx, w)
        centre[i] = c
        fit[0, i] = f0  # arctan2's two arguments, then the mean
        fit[1, i] = f1
        fit[2, i] = mx
        fit[3, i] = my
        single[i] = one


@jit
def _contour_orient(angles, rows, m, centre, fit, tangent, single, alpha):  # type: ignore[no-untyped-def]
    half_pi = PI / 2
    for i in range(m):
        direction = angles[centre[i]] + half_pi if single[i] else 0.5 * tangent[i]
        normal = direction + half_pi
        towards = -(math.cos(normal) * fit[2, i] + math.sin(normal) * fit[3, i])
        if not towards >= 0.0:
            normal = normal + PI
        theta0 = normal + half_pi
        alpha[rows[i]] = _mod(-theta0, TWO_PI)


def contour_alpha_pieces(angles, ranges, hit, gap, corner, window):  # type: ignore[no-untyped-def]
    """fctl.sensing.contour.contour_alpha, for window <= CONTOUR_MAX_WINDOW, in the five pieces
    (every fan; contour_alpha's fallback)."""
    n, r = ranges.shape
    rows, seen = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.bool_)
    m = _contour_rows(hit, rows, seen)
    alpha = np.zeros(n)
    if m == 0:  # most ticks in open terrain
        return alpha, seen
    rows = rows[:m]
    pts, seg = np.empty((2, m, r)), np.empty((2, m, max(r - 1, 0)))  # (x, y) of the points, of the segments
    _contour_points(angles, ranges, rows, pts, seg)
    heading = np.arctan2(seg[1], seg[0])
    turn = np.empty((2, m, max(r - 2, 0)))  # sin and cos of the turns
    _contour_turn(heading, turn[0], turn[1])
    centre, fit, single = np.empty(m, dtype=np.int64), np.empty((4, m)), np.empty(m, dtype=np.bool_)
    _contour_fit(ranges, hit, rows, m, pts, seg, np.arctan2(turn[0], turn[1]), gap, corner, window, centre, fit, single)
    _contour_orient(angles, rows, m, centre, fit, np.arctan2(fit[0], fit[1]), single, alpha)
    return alpha, seen


# -- the contour in one pass (fctl.sensing.contour.contour_alpha, fctl.sensing.obstacle) --------------
# _runs compares each turn between neighbouring segments with the corner and does nothing else
# with it or with the headings it comes from. Here the turn is atan2(|u x v|, u . v) of the two
# segments u, v (one C library atan2 a bend, no headings): it and numpy's
# |angle(exp(1j * (arctan2(v) - arctan2(u))))| are the same angle in [0, pi], each within ~1e-15
# rad of it (a few units in the last place of each arctan2 and of the products), so where this
# turn lies further than TURN_MARGIN from the corner both give the same runs, and from the runs on
# this pass does the five pieces' arithmetic (_contour_row_fit). A turn nearer the corner than
# that, or a segment shorter than SHORT_SEGMENT (its products could underflow; atan2's signed-zero
# cases), sends the fan to the five pieces instead (contour_one_pass: None). The tangent's
# arctan2, which alpha is made of, stays numpy's, between this pass and _contour_orient.
TURN_MARGIN = 1e-9  # rad: ~1e5 times the largest disagreement of the two turns
SHORT_SEGMENT = 1e-150  # squared length (m^2): the products of two longer ones are normal numbers


@jit
def _contour_trace(angles, ranges, hit, gap, corner, window, ints, flags, fit):  # type: ignore[no-untyped-def]
    # ints: the rows fitted and their centres; flags: seen (by robot) and single (by row fitted);
    # fit (5, N): _contour_fit's four rows (zeros past the rows fitted, for arctan2 to read) and
    # alpha, zeroed here for _contour_orient. The rows fitted, or -1 for the five pieces.
    n, r = ranges.shape
    anyone = False  # most ticks in open terrain: nobody sees anything, and nothing is allocated
    for row in range(n):
        seen = False
        for k in range(r):
            if hit[row, k]:
                seen = True
                break
        flags[0, row] = seen
        anyone |= seen
    if not anyone:
        for i in range(n):
            for j in range(5):
                fit[j, i] = 0.0
        return 0
    segs = max(r - 1, 0)
    c, s, px, py = np.empty(r), np.empty(r), np.empty(r), np.empty(r)
    sx, sy, seg2, joined = np.empty(segs), np.empty(segs), np.empty(segs), np.empty(segs, dtype=np.bool_)
    bent = np.empty(max(r - 2, 0), dtype=np.bool_)
    label, cross, near, idx, w = _contour_scratch(r, window)
    for k in range(r):
        c[k] = math.cos(angles[k])
        s[k] = math.sin(angles[k])
    m = 0
    for row in range(n):
        if not flags[0, row]:
            continue
        for k in range(r):
            px[k] = ranges[row, k] * c[k]
            py[k] = ranges[row, k] * s[k]
        for k in range(segs):
            sx[k] = px[k + 1] - px[k]
            sy[k] = py[k + 1] - py[k]
            seg2[k] = sx[k] * sx[k] + sy[k] * sy[k]
            joined[k] = hit[row, k + 1] and hit[row, k] and math.sqrt(seg2[k]) <= gap
        for k in range(r - 2):
            bent[k] = False
            if joined[k] and joined[k + 1]:  # else _runs breaks there whatever the turn
                if seg2[k] < SHORT_SEGMENT or seg2[k + 1] < SHORT_SEGMENT:
                    return -1
                turn = math.atan2(abs(sx[k] * sy[k + 1] - sy[k] * sx[k + 1]), sx[k] * sx[k + 1] + sy[k] * sy[k + 1])
                if not abs(turn - corner) > TURN_MARGIN:
                    return -1
                bent[k] = turn > corner
        centre, f0, f1, mx, my, one = _contour_row_fit(ranges, hit, row, px, py, joined, bent, window, label, cross, near, idx, w)
        ints[0, m] = row
        ints[1, m] = centre
        fit[0, m] = f0
        fit[1, m] = f1
        fit[2, m] = mx
        fit[3, m] = my
        flags[1, m] = one
        m += 1
    for i in range(n):
        fit[4, i] = 0.0
        if i >= m:
            for j in range(4):
                fit[j, i] = 0.0
    return m


def _contour_finish(angles, m, ints, flags, fit):  # type: ignore[no-untyped-def]
    # alpha (fit[4]) of _contour_trace's m > 0 rows: numpy's arctan2 of the tangent, then _contour_orient
    _contour_orient(angles, ints[0], m, ints[1], fit, np.arctan2(fit[0], fit[1]), flags[1], fit[4])


def contour_one_pass(angles, ranges, hit, gap, corner, window):  # type: ignore[no-untyped-def]
    """contour_alpha_pieces' alpha and seen in one compiled pass and numpy's arctan2, or None
    where a turn lies within TURN_MARGIN of the corner (the five pieces decide it)."""
    n = ranges.shape[0]
    ints, flags, fit = np.empty((2, n), dtype=np.int64), np.empty((2, n), dtype=np.bool_), np.empty((5, n))
    m = _contour_trace(angles, ranges, hit, gap, corner, window, ints, flags, fit)
    if m < 0:
        return None
    if m:
        _contour_finish(angles, m, ints, flags, fit)
    return fit[4], flags[0]


def contour_alpha(angles, ranges, hit, gap, corner, window):  # type: ignore[no-untyped-def]
    """fctl.sensing.contour.contour_alpha, for window <= CONTOUR_MAX_WINDOW."""
    out = contour_one_pass(angles, ranges, hit, gap, corner, window)
    return contour_alpha_pieces(angles, ranges, hit, gap, corner, window) if out is None else out


@jit
def _obstacle_sample(uid, frac, is_robot, start_offset, span, reach, angles, gap, corner, window, hit, ranges, near_fit, ints, flags):  # type: ignore[no-untyped-def]
    _obstacle_clean(uid, frac, is_robot, start_offset, span, reach, hit, np.empty(ranges.shape), ranges, near_fit[0])
    return _contour_trace(angles, ranges, hit, gap, corner, window, ints, flags, near_fit[1:])


def obstacle_sample(uid, frac, is_robot, start_offset, span, reach, angles, gap, corner, window):  # type: ignore[no-untyped-def]
    """obstacle_clean, then contour_alpha of its ranges and hits, in one compiled call where the
    contour takes one pass: hit, ranges, nearest, alpha, seen."""
    hit, ranges, near_fit, ints, flags = _obstacle_buffers(start_offset.shape)
    m = _obstacle_sample(uid, frac, is_robot, start_offset, span, reach, angles, gap, corner, window, hit, ranges, near_fit, ints, flags)
    return _obstacle_finished(m, angles, gap, corner, window, hit, ranges, near_fit, ints, flags)


def _obstacle_buffers(shape):  # type: ignore[no-untyped-def]
    n = shape[0]
    # hit, ranges; nearest, then _contour_trace's fit and alpha; its ints and flags
    return np.empty(shape, dtype=np.bool_), np.empty(shape), np.empty((6, n)), np.empty((2, n), dtype=np.int64), np.empty((2, n), dtype=np.bool_)


def _obstacle_finished(m, angles, gap, corner, window, hit, ranges, near_fit, ints, flags):  # type: ignore[no-untyped-def]
    # obstacle_sample after its compiled call (m: _contour_trace's answer): the reading's arrays.
    if m < 0:
        alpha, seen = contour_alpha_pieces(angles, ranges, hit, gap, corner, window)
        return hit, ranges, near_fit[0], alpha, seen
    if m:
        _contour_finish(angles, m, ints, flags, near_fit[1:])
    return hit, ranges, near_fit[0], near_fit[5], flags[0]


@jit
def _sample_first(uid, frac, is_robot, start_offset, span, reach, angles, gap, corner, window, hit, ranges, near_fit, ints, flags, poses, targets, first):  # type: ignore[no-untyped-def]
    # sample_pair's first call: the obstacle sample, and the neighbour sample's relative rows.
    _relative_rows(poses, targets, first)
    return _obstacle_sample(uid, frac, is_robot, start_offset, span, reach, angles, gap, corner, window, hit, ranges, near_fit, ints, flags)


def sample_pair(uid, frac, split, is_robot, start_offset, span, reach, angles, gap, corner, window, poses, targets, has, sensor, followers, robot_uids, prev_d, prev_beta, prev_gamma, prev_ever):  # type: ignore[no-untyped-def]
    """The paper's two sensors' samples of one tick (TickKernel's paired plan): obstacle_sample
    of the fan's hits (the first ``split`` rays) and neighbour_sample_clean with the sight
    lines' (the rest), in two compiled calls around numpy's arctan2 instead of three: the
    obstacle reading's five arrays, the neighbour reading's five, then the true d, beta, gamma
    to each robot's target (relative_state's: the tick's ground truth, computed on the way)."""
    n = targets.shape[0]
    hit, ranges, near_fit, ints, flags = _obstacle_buffers(start_offset.shape)
    first = np.empty((4, n))  # dx, dy, d, gamma
    m = _sample_first(uid[:split], frac[:split], is_robot, start_offset, span, reach, angles, gap, corner, window, hit, ranges, near_fit, ints, flags, poses, targets, first)
    obstacle = _obstacle_finished(m, angles, gap, corner, window, hit, ranges, near_fit, ints, flags)
    out, seen = np.empty((4, n)), np.empty((2, n), dtype=np.bool_)
    _neighbour_sample_rows(np.arctan2(first[1], first[0]), poses, targets, first, has, sensor, followers, uid[split:], robot_uids, prev_d, prev_beta, prev_gamma, prev_ever, out, seen)
    return (*obstacle, out[0], out[1], out[2], seen[0], seen[1], first[2], out[3], first[3])


# -- fctl.controllers ------------------------------------------------------------------------------
@jit
def _saturate(v, omega, v_prev, omega_prev, dt, v_max, omega_max, wheel_max, wheel_radius, track_width, accel_max, alpha_max, v_out, w_out):  # type: ignore[no-untyped-def]
    n = v.shape[0]
    for i in range(n):
        vi = v[i] if math.isfinite(v[i]) else 0.0
        wi = omega[i] if math.isfinite(omega[i]) else 0.0
        peak = _maximum(abs(vi), abs(wi))
        if peak > HUGE_COMMAND:
            shrink = HUGE_COMMAND / peak
            vi = vi * shrink
            wi = wi * shrink
        half = 0.5 * track_width[i]
        abs_v = abs(vi)
        abs_w = abs(wi)
        wheel = (abs_v + abs_w * half) / _maximum(wheel_radius[i], 1e-9)
        if abs_v > v_max[i] or abs_w > omega_max[i] or wheel > wheel_max[i]:
            scale = 1.0
            if abs_v > v_max[i]:
                scale = _minimum(scale, v_max[i] / abs_v)
            if abs_w > omega_max[i]:
                scale = _minimum(scale, omega_max[i] / abs_w)
            if wheel > wheel_max[i]:
                scale = _minimum(scale, wheel_max[i] / wheel)
            vi = vi * scale
            wi = wi * scale
        dv = vi - v_prev[i]
        dw = wi - omega_prev[i]
        lim_v = accel_max[i] * dt
        lim_w = alpha_max[i] * dt
        abs_dv = abs(dv)
        abs_dw = abs(dw)
        if abs_dv > lim_v or abs_dw > lim_w:
            s = 1.0
            if abs_dv > lim_v:
                s = _minimum(s, lim_v / abs_dv)
            if abs_dw > lim_w:
                s = _minimum(s, lim_w / abs_dw)
            dv = dv * s
            dw = dw * s
        v_out[i] = v_prev[i] + dv
        w_out[i] = omega_prev[i] + dw


def saturate(v, omega, v_prev, omega_prev, dt, v_max, omega_max, wheel_max, wheel_radius, track_width, accel_max, alpha_max):  # type: ignore[no-untyped-def]
    """fctl.controllers.saturate.saturate; every limit an (N,) array."""
    v_out, w_out = np.empty(v.shape[0]), np.empty(v.shape[0])
    _saturate(v, omega, v_prev, omega_prev, dt, v_max, omega_max, wheel_max, wheel_radius, track_width, accel_max, alpha_max, v_out, w_out)
    return v_out, w_out


@jit
def _integrate_unicycle(poses, v, omega, dt, out):  # type: ignore[no-untyped-def]
    n = poses.shape[0]
    for i in range(n):
        half = 0.5 * omega[i] * dt
        y = PI * (half / PI)
        if y == 0.0:
            y = EPS
        chord = v[i] * dt * (math.sin(y) / y)
        mid = poses[i, 2] + half
        out[i, 0] = poses[i, 0] + chord * math.cos(mid)
        out[i, 1] = poses[i, 1] + chord * math.sin(mid)
        out[i, 2] = _wrap(poses[i, 2] + omega[i] * dt)


def integrate_unicycle(poses, v, omega, dt):  # type: ignore[no-untyped-def]
    """fctl.sim.dynamics.integrate_unicycle (np.sinc spelled out: sin(y) / y, y = pi * x)."""
    out = np.empty_like(poses)
    _integrate_unicycle(poses, v, omega, dt, out)
    return out


@jit
def weights_one(alpha_s, beta_a, has_avoid, has_serial, has_parallel, contour_seen):  # type: ignore[no-untyped-def]
    # One robot's eq. (12) weights (avoid, serial, parallel); also fctl.fast.decide's.
    a_s = _minimum(_maximum(alpha_s, 0.0), 1.0)
    b_a = _minimum(_maximum(beta_a, 0.0), 1.0)
    avoid_on = has_avoid and contour_seen
    if avoid_on:
        if not has_serial:
            a_s = 1.0
    else:
        a_s = 0.0
    if has_parallel:
        if not (avoid_on or has_serial):
            b_a = 0.0
    else:
        b_a = 1.0
    w_s = b_a * (1.0 - a_s)
    if not (avoid_on or has_serial or has_parallel):
        w_s = 0.0
    return b_a * a_s, w_s, 1.0 - b_a


@jit
def _blend_weights(alpha_s, beta_a, has_avoid, has_serial, has_parallel, contour_seen, w_a, w_s, w_p):  # type: ignore[no-untyped-def]
    n = alpha_s.shape[0]
    for i in range(n):
        w_a[i], w_s[i], w_p[i] = weights_one(alpha_s[i], beta_a[i], has_avoid[i], has_serial[i], has_parallel[i], contour_seen[i])


def blend_weights(alpha_s, beta_a, has_avoid, has_serial, has_parallel, contour_seen):  # type: ignore[no-untyped-def]
    """fctl.controllers.blend.blend_weights: (avoid, serial, parallel) weights."""
    n = alpha_s.shape[0]
    w_a, w_s, w_p = np.empty(n), np.empty(n), np.empty(n)
    _blend_weights(alpha_s, beta_a, has_avoid, has_serial, has_parallel, contour_seen, w_a, w_s, w_p)
    return w_a, w_s, w_p


@jit
def blend_term(weight: float, term: float) -> float:
    # LawTable's _mix for one element: weight * term where weight > 0, non-finite terms as 0
    if weight > 0.0:
        return weight * (term if math.isfinite(term) else 0.0)
    return 0.0


@jit
def _mix(w_a, w_s, w_p, t_a, t_s, t_p, out):  # type: ignore[no-untyped-def]
    n = w_a.shape[0]
    for i in range(n):
        out[i] = blend_term(w_a[i], t_a[i]) + blend_term(w_s[i], t_s[i]) + blend_term(w_p[i], t_p[i])


def mix(w_a, w_s, w_p, t_a, t_s, t_p):  # type: ignore[no-untyped-def]
    """The blended command of eq. (12): the three weighted terms summed left to right."""
    out = np.empty(w_a.shape[0])
    _mix(w_a, w_s, w_p, t_a, t_s, t_p, out)
    return out


@jit
def _blend(w_a, w_s, w_p, v_a, v_s, v_p, o_a, o_s, o_p, f_a, f_s, f_p, v, omega, singular):  # type: ignore[no-untyped-def]
    for i in range(w_a.shape[0]):
        v[i] = blend_term(w_a[i], v_a[i]) + blend_term(w_s[i], v_s[i]) + blend_term(w_p[i], v_p[i])
        omega[i] = blend_term(w_a[i], o_a[i]) + blend_term(w_s[i], o_s[i]) + blend_term(w_p[i], o_p[i])
        singular[i] = (w_a[i] > 0.0 and f_a[i]) or (w_s[i] > 0.0 and f_s[i]) or (w_p[i] > 0.0 and f_p[i])


def blend(w_a, w_s, w_p, v_a, v_s, v_p, o_a, o_s, o_p, f_a, f_s, f_p):  # type: ignore[no-untyped-def]
    """fctl.engine.laws.LawTable.command's blend of (v, omega), ``mix`` of each, and its
    singular flags: a slot's flags count where its weight is positive."""
    n = w_a.shape[0]
    v, omega, singular = np.empty(n), np.empty(n), np.empty(n, dtype=np.bool_)
    _blend(w_a, w_s, w_p, v_a, v_s, v_p, o_a, o_s, o_p, f_a, f_s, f_p, v, omega, singular)
    return v, omega, singular


@jit
def serial_one(d, beta, gamma, v_target, d0, beta0, k, min_cos, min_distance):  # type: ignore[no-untyped-def]
    # One robot's eq. (3), (v, omega, singular); also fctl.fast.decide's serial term.
    cos_raw = math.cos(beta)
    cos_b = math.copysign(min_cos, cos_raw) if abs(cos_raw) < min_cos else cos_raw
    d_safe = _maximum(d, min_distance)
    k_safe = _maximum(k, 1e-12)
    v = k / cos_b * (d - d0 * math.cos(beta - beta0) + v_target / k_safe * math.cos(gamma + beta))
    omega = k / (d_safe * cos_b) * (d * math.sin(beta) - d0 * math.sin(beta0) - v_target / k_safe * math.sin(gamma))
    return v, omega, abs(cos_raw) < min_cos or d < min_distance


@jit
def _serial(d, beta, gamma, v_target, d0, beta0, k, min_cos, min_distance, v, omega, singular):  # type: ignore[no-untyped-def]
    for i in range(d.shape[0]):
        v[i], omega[i], singular[i] = serial_one(d[i], beta[i], gamma[i], v_target[i], d0[i], beta0[i], k[i], min_cos, min_distance)


def serial(d, beta, gamma, v_target, d0, beta0, k, min_cos, min_distance):  # type: ignore[no-untyped-def]
    """fctl.controllers.serial.serial and serial_law's singular flags."""
    n = d.shape[0]
    v, omega, singular = np.empty(n), np.empty(n), np.empty(n, dtype=np.bool_)
    _serial(d, beta, gamma, v_target, d0, beta0, k, min_cos, min_distance, v, omega, singular)
    return v, omega, singular


@jit
def parallel_one(d, beta, gamma, v_target, omega_target, d0, beta0, k1, k2):  # type: ignore[no-untyped-def]
    # One robot's eq. (7)-(8), (v, omega); also fctl.fast.decide's parallel term.
    s = -1.0 if beta0 < 0.0 else 1.0  # np.where(beta0 < 0, -1, 1): NaN takes 1
    b, g, w_t = s * beta, s * gamma, s * omega_target
    v = (v_target + w_t * d0) - d0 * ((g + k1 * (d - d0)) + k2 * _wrap(b - PI / 2))
    return v, s * (w_t - g)


@jit
def _parallel(d, beta, gamma, v_target, omega_target, d0, beta0, k1, k2, v, omega):  # type: ignore[no-untyped-def]
    for i in range(d.shape[0]):
        v[i], omega[i] = parallel_one(d[i], beta[i], gamma[i], v_target[i], omega_target[i], d0[i], beta0[i], k1[i], k2[i])


def parallel(d, beta, gamma, v_target, omega_target, d0, beta0, k1, k2):  # type: ignore[no-untyped-def]
    """fctl.controllers.parallel.parallel, eq. (7)-(8)."""
    v, omega = np.empty(d.shape[0]), np.empty(d.shape[0])
    _parallel(d, beta, gamma, v_target, omega_target, d0, beta0, k1, k2, v, omega)
    return v, omega


@jit
def avoid_one(alpha, k1, k2):  # type: ignore[no-untyped-def]
    # One robot's eq. (11), (v, omega); also fctl.fast.decide's avoidance term.
    a = _mod(alpha, TWO_PI)
    return (k1 * math.cos(2.0 * a) if a <= PI else k1), -k2 * math.cos(a)


@jit
def _avoid(alpha, k1, k2, v, omega):  # type: ignore[no-untyped-def]
    for i in range(alpha.shape[0]):
        v[i], omega[i] = avoid_one(alpha[i], k1[i], k2[i])


def avoid(alpha, k1, k2):  # type: ignore[no-untyped-def]
    """fctl.controllers.avoid.avoid, eq. (11)."""
    v, omega = np.empty(alpha.shape[0]), np.empty(alpha.shape[0])
    _avoid(alpha, k1, k2, v, omega)
    return v, omega

# -- fctl.engine.kernel ------------------------------------------------------------------------------
@jit
def error_one(d, beta, d0, beta0):  # type: ignore[no-untyped-def]
    # One follower's position_error; also fctl.fast.decide's.
    ex = d * math.cos(beta) - d0 * math.cos(beta0)
    ey = d * math.sin(beta) - d0 * math.sin(beta0)
    return math.hypot(ex, ey)


@jit
def _follower_error(followers, d, beta, d0, beta0, out):  # type: ignore[no-untyped-def]
    n = d.shape[0]
    for i in range(n):
        out[i] = error_one(d[i], beta[i], d0[i], beta0[i]) if followers[i] else 0.0


def follower_error(followers, d, beta, d0, beta0):  # type: ignore[no-untyped-def]
    """where(followers, position_error(d, beta, d0, beta0), 0): fctl.results.measures."""
    out = np.empty(d.shape[0])
    _follower_error(followers, d, beta, d0, beta0, out)
    return out


@jit
def _parked_flags(v_sent, w_sent, tgt, parked_since, t, followers, parallel, parked_after, parked_before, singular, singular_before, since, parked):  # type: ignore[no-untyped-def]
    n = tgt.shape[0]
    news = False
    for i in range(n):
        j = tgt[i]
        still = abs(v_sent[j]) < 1e-9 and abs(w_sent[j]) < 1e-9
        since[i] = parked_since[i] if still else t
        parked[i] = followers[i] and parallel[i] and (t - since[i] >= parked_after)
        if (parked[i] and not parked_before[i]) or (singular[i] and not singular_before[i]):
            news = True
    return news


def parked_flags(v_sent, w_sent, tgt, parked_since, t, followers, parallel, parked_after, parked_before, singular, singular_before):  # type: ignore[no-untyped-def]
    """TickKernel._report_numerics' arithmetic: the new parked_since and parked flags, and
    whether any robot newly parked or newly singular (then the kernel reports them)."""
    n = tgt.shape[0]
    since, parked = np.empty(n), np.empty(n, dtype=np.bool_)
    news = _parked_flags(v_sent, w_sent, tgt, parked_since, t, followers, parallel, parked_after, parked_before, singular, singular_before, since, parked)
    return since, parked, news


@jit
def _count_mode_time(mode_time, mode, dt):  # type: ignore[no-untyped-def]
    for i in range(mode.shape[0]):
        mode_time[i, mode[i]] += dt


def count_mode_time(mode_time, mode, dt):  # type: ignore[no-untyped-def]
    """mode_time[arange(N), mode] += dt, in place (one robot a row: no index repeats)."""
    _count_mode_time(mode_time, mode, dt)


# -- fctl.sim.build.write_poses --------------------------------------------------------------------
@jit
def _base_frames(target, base_z, pos, quat):  # type: ignore[no-untyped-def]
    n = target.shape[0]
    for i in range(n):
        half = 0.5 * target[i, 2]
        quat[i, 2] = math.sin(half)
        quat[i, 3] = math.cos(half)
        pos[i, 0] = target[i, 0]
        pos[i, 1] = target[i, 1]
        pos[i, 2] = base_z[i]


def base_frames(target, base_z):  # type: ignore[no-untyped-def]
    """Base positions (x, y, base_z) and yaw quaternions (0, 0, sin(yaw/2), cos(yaw/2))."""
    n = target.shape[0]
    pos, quat = np.empty((n, 3)), np.zeros((n, 4))
    _base_frames(target, base_z, pos, quat)
    return pos, quat


# -- fctl.engine.safety ------------------------------------------------------------------------------
@jit
def _pair_distances(xy, i, j, out):  # type: ignore[no-untyped-def]
    m = i.shape[0]
    for k in range(m):
        out[k] = math.hypot(xy[i[k], 0] - xy[j[k], 0], xy[i[k], 1] - xy[j[k], 1])


def pair_distances(xy, i, j):  # type: ignore[no-untyped-def]
    out = np.empty(i.shape[0])
    _pair_distances(xy, i, j, out)
    return out


@jit
def _clearance_lower_bound(xy, aabb, out):  # type: ignore[no-untyped-def]
    n = xy.shape[0]
    m = aabb.shape[0]
    for p in range(n):
        x = xy[p, 0]
        y = xy[p, 1]
        low = np.inf
        for b in range(m):
            gx = _maximum(_maximum(aabb[b, 0] - x, x - aabb[b, 2]), 0.0)
            gy = _maximum(_maximum(aabb[b, 1] - y, y - aabb[b, 3]), 0.0)
            gx *= gx
            gy *= gy
            gx += gy
            if gx < low or gx != gx:
                low = gx
        out[p] = math.sqrt(low)


def clearance_lower_bound(xy, aabb):  # type: ignore[no-untyped-def]
    """SafetyMonitor.clearance_lower_bound (inf where there are no boxes)."""
    out = np.empty(xy.shape[0])
    _clearance_lower_bound(xy, aabb, out)
    return out


@jit
def _outside_bounds(xy, xmin, xmax, ymin, ymax, out):  # type: ignore[no-untyped-def]
    for k in range(xy.shape[0]):
        x = xy[k, 0]
        y = xy[k, 1]
        out[k] = (x < xmin) | (x > xmax) | (y < ymin) | (y > ymax)


def outside_bounds(xy, xmin, xmax, ymin, ymax):  # type: ignore[no-untyped-def]
    """safety.outside_bounds of a world with bounds (the limits as floats)."""
    out = np.empty(xy.shape[0], dtype=np.bool_)
    _outside_bounds(xy, xmin, xmax, ymin, ymax, out)
    return out


# -- per-tick plumbing of one run (fctl.sim, fctl.sensing): buffers and fused steps -----------------
@jit
def _finite_base_frames(target, base_z, pos, quat):  # type: ignore[no-untyped-def]
    for i in range(target.shape[0]):
        for c in range(3):
            if not math.isfinite(target[i, c]):
                return False
    _base_frames(target, base_z, pos, quat)
    return True


@jit
def step_frames(poses, v, omega, dt, base_z, new, pos, quat):  # type: ignore[no-untyped-def]
    """integrate_unicycle into ``new``, then base_frames_into of it, in one call: whether ``new``
    is finite (its frames are written only then)."""
    _integrate_unicycle(poses, v, omega, dt, new)
    return _finite_base_frames(new, base_z, pos, quat)


def base_frames_into(target, base_z, pos, quat):  # type: ignore[no-untyped-def]
    """np.isfinite(target).all(), and where it holds base_frames into the caller's buffers,
    reused tick to tick (quat's first two columns zero)."""
    return _finite_base_frames(target, base_z, pos, quat)


@jit
def _neighbour_sample_clean(heading_to, poses, targets, d, gamma, has, rng, half_fov, followers, los_uid, robot_uids, bias_d, bias_beta, prev_d, prev_beta, prev_gamma, prev_ever, beta, ok, md, mb, mg, lost, ever):  # type: ignore[no-untyped-def]
    _relative_bearing(heading_to, poses, targets, beta)
    _neighbour_visible_los(has, d, beta, rng, half_fov, followers, los_uid, robot_uids, targets, ok)
    _neighbour_clean(ok, has, d, beta, gamma, bias_d, bias_beta, prev_d, prev_beta, prev_gamma, prev_ever, md, mb, mg, lost, ever)


@jit
def _relative_rows(poses, targets, first):  # type: ignore[no-untyped-def]
    _relative_first(poses, targets, first[0], first[1], first[2], first[3])


@jit
def _neighbour_sample_rows(heading_to, poses, targets, first, has, sensor, followers, los_uid, robot_uids, prev_d, prev_beta, prev_gamma, prev_ever, out, flags):  # type: ignore[no-untyped-def]
    # out: the reading's d, beta, gamma, then the true beta (relative_bearing's), kept as the tick's truth
    ok = np.empty(targets.shape[0], dtype=np.bool_)
    _neighbour_sample_clean(heading_to, poses, targets, first[2], first[3], has, sensor[0], sensor[1], followers, los_uid, robot_uids, sensor[2], sensor[3], prev_d, prev_beta, prev_gamma, prev_ever, out[3], ok, out[0], out[1], out[2], flags[0], flags[1])


def neighbour_sample_clean(poses, targets, has, sensor, followers, los_uid, robot_uids, prev_d, prev_beta, prev_gamma, prev_ever):  # type: ignore[no-untyped-def]
    """A clean sensor's sample at the robots' centres: relative_first, numpy's arctan2 of its
    dy, dx, then relative_bearing, neighbour_visible_los (no followers, no sight lines:
    neighbour_visible) and neighbour_clean in one call; ``sensor`` (4, N) holds the range, half
    the field of view, bias_d and bias_beta. d, beta, gamma, lost, ever: rows of two arrays (two
    allocations a sample instead of nine); then the true d, beta, gamma it computed on the way
    (relative_state's: the tick's ground truth)."""
    n = targets.shape[0]
    first = np.empty((4, n))  # dx, dy, d, gamma
    _relative_rows(poses, targets, first)
    out, flags = np.empty((4, n)), np.empty((2, n), dtype=np.bool_)
    _neighbour_sample_rows(np.arctan2(first[1], first[0]), poses, targets, first, has, sensor, followers, los_uid, robot_uids, prev_d, prev_beta, prev_gamma, prev_ever, out, flags)
    return out[0], out[1], out[2], flags[0], flags[1], first[2], out[3], first[3]


# -- the load-time check -----------------------------------------------------------------------------
@jit
def _libm_probe_into(x, y, out):  # type: ignore[no-untyped-def]
    for i in range(x.shape[0]):
        out[0, i] = math.sin(x[i])
        out[1, i] = math.cos(x[i])
        out[2, i] = math.hypot(x[i], y[i])
        out[3, i] = math.sqrt(abs(x[i]))
        out[4, i] = np.fmod(x[i], y[i])
        out[5, i] = math.cos(x[i])  # np.exp(1j * x), as _contour_turn spells it
        out[6, i] = math.sin(0.0 + x[i])


def _libm_probe(x, y):  # type: ignore[no-untyped-def]
    out = np.empty((7, x.shape[0]))
    _libm_probe_into(x, y, out)
    return out


def agrees_with_numpy(samples: int = 4096) -> bool:
    """Whether this machine's numpy computes sin, cos, hypot, sqrt and fmod, and the complex
    exp of i x, as the C library does (the functions the twins use), bit for bit, on inputs
    over the ranges a tick meets. Where it does not (a numpy with SIMD versions of them),
    the twins are not used. The inputs are fixed: Weyl sequences (multiples of irrational
    numbers, modulo 1) spread evenly over those ranges, and the wrap's points; nothing random
    is drawn, so the check never imports numpy.random (~10 ms)."""
    k = np.arange(samples, dtype=np.float64)
    u, v = (k * 0.6180339887498949) % 1.0, (k * 0.7548776662466927) % 1.0
    wide = k[: samples // 4]
    x = np.concatenate([20.0 * u - 10.0, 4e3 * ((wide * 0.5698402909980532) % 1.0) - 2e3, [0.0, -0.0, np.pi, -np.pi]])
    y = np.concatenate([20.0 * v - 10.0, 6.0 * ((wide * 0.7548776662466927) % 1.0) - 3.0, [1.0, -1.0, 2 * np.pi, 2 * np.pi]])
    got = _libm_probe(x, y)
    turn = np.exp(1j * x)
    want = (np.sin(x), np.cos(x), np.hypot(x, y), np.sqrt(np.abs(x)), np.fmod(x, y), turn.real, turn.imag)
    return all(np.array_equal(g.view(np.int64), w.view(np.int64)) for g, w in zip(got, want, strict=True))


# -- fctl.engine.safety: the quiet test of a check ---------------------------------------------------
@jit
def _pair_contacts(xy, i, j, reach, floor, dist, touch):  # type: ignore[no-untyped-def]
    below = False
    for k in range(i.shape[0]):
        d = math.hypot(xy[i[k], 0] - xy[j[k], 0], xy[i[k], 1] - xy[j[k], 1])
        dist[k] = d
        touch[k] = d < reach[k]
        below |= d < floor[k]
    return below


def pair_contacts(xy, i, j, reach, floor):  # type: ignore[no-untyped-def]
    """safety.pair_contacts: the pairs' distances, which touch (closer than ``reach``) and
    whether any is below ``floor`` (both arrays as the pairs)."""
    dist, touch = np.empty(i.shape[0]), np.empty(i.shape[0], dtype=np.bool_)
    below = _pair_contacts(xy, i, j, reach, floor, dist, touch)
    return dist, touch, below


@jit
def _obstacle_bounds(xy, aabb, radius, floor, out):  # type: ignore[no-untyped-def]
    _clearance_lower_bound(xy, aabb, out)
    below = False
    for p in range(xy.shape[0]):
        out[p] -= radius[p]
        below |= out[p] < floor[p]
    return below


def obstacle_bounds(xy, aabb, radius, floor):  # type: ignore[no-untyped-def]
    """safety.obstacle_bounds of a world with obstacles: the clearance bounds less ``radius``
    and whether any is below ``floor`` (both arrays as the robots)."""
    out = np.empty(xy.shape[0])
    below = _obstacle_bounds(xy, aabb, radius, floor, out)
    return out, below


@jit
def quiet_check(xy, i, j, reach, aabb, radius, limits, touching, outside, paired, a, b, first, min_robot, min_obstacle):  # type: ignore[no-untyped-def]
    """Whether a small team's check of a run alone finds nothing to report, as its last one did:
    0 where it may (nothing written: the full check decides), else QUIET (fctl.fast.layout) with
    QUIET_ROBOT_BELOW and QUIET_OBSTACLE_BELOW where a pair or a robot's bound was below its
    floor and its run's closest distance was lowered here, as the full check lowers it.

    Quiet: no robot touching, outside or in a touching pair at the last check; no pair touching
    now; nobody outside ``limits`` (xmin, xmax, ymin, ymax; empty: no bounds); every robot whose
    bound is below its floor at a positive clearance (polygon_distance_one of the outlines a, b,
    first; none given: a world with a cylinder, whose distances only the full check measures).
    The comparisons are pair_contacts', obstacle_bounds', outside_bounds' and
    _merge_clearances', the floors SafetyStack.floors' of a run alone (its closest robot distance
    so far for every pair, its closest obstacle distance so far, at least 0, for every robot); a
    NaN or a clearance of zero (whose minimum's sign is numpy's min's) is left to the full check."""
    robot_floor = min_robot[0]
    obstacle_floor = _maximum(min_obstacle[0], 0.0)
    for k in range(touching.shape[0]):
        if touching[k] or outside[k] or paired[k]:
            return 0
    low_pair = np.inf
    pair_below = False
    for k in range(i.shape[0]):
        d = math.hypot(xy[i[k], 0] - xy[j[k], 0], xy[i[k], 1] - xy[j[k], 1])
        if d < reach[k] or d != d:
            return 0
        pair_below |= d < robot_floor
        if d < low_pair:
            low_pair = d
    if limits.shape[0]:
        for k in range(xy.shape[0]):
            x = xy[k, 0]
            y = xy[k, 1]
            if (x < limits[0]) | (x > limits[1]) | (y < limits[2]) | (y > limits[3]):
                return 0
    bound = np.empty(xy.shape[0])
    _clearance_lower_bound(xy, aabb, bound)
    low_obstacle = np.inf
    obstacle_below = False
    for p in range(xy.shape[0]):
        if bound[p] - radius[p] < obstacle_floor:
            if a.shape[0] == 0:
                return 0
            c = polygon_distance_one(xy[p, 0], xy[p, 1], a, b, first) - radius[p]
            if not c > 0.0:  # touching, a zero, or NaN
                return 0
            obstacle_below = True
            if c < low_obstacle:
                low_obstacle = c
    status = QUIET
    if pair_below:
        if low_pair < min_robot[0]:
            min_robot[0] = low_pair
        status |= QUIET_ROBOT_BELOW
    if obstacle_below:
        if low_obstacle < min_obstacle[0]:
            min_obstacle[0] = low_obstacle
        status |= QUIET_OBSTACLE_BELOW
    return status


# -- fctl.engine.safety._gridded_contacts: a large team's close pairs through a grid ----------------
# Cells from the origin past which a centre goes the numpy way (safety.close_pairs): floor(x /
# cell) as an int64 and the neighbouring cells' numbers stay exact well below 2^63.
GRID_CELLS = 2.0**50
# A pair is measured (hypot, tens of ns) only where its squared distance is below this times the
# square of a distance it is compared with (the cell, the least so far, its reach): far above the
# few ulps by which the rounded square can differ from the square of the rounded hypot.
NEAR_SQUARED = 1.0 + 1e-6


@jit
def _cell_bucket(ix, iy, stride, mask):  # type: ignore[no-untyped-def]
    # Linear, as fctl.world2d.grid's: the cells a robot looks in are three runs of buckets that
    # the next robot in bucket order looks in too. Any bucket serves (a lookup compares the
    # cells); the masks keep the product far from overflowing.
    return (ix + (iy & mask) * stride) & mask


@jit
def _bin_cells(xy, cell, radius, cx, cy, start, items, sorted_rows):  # type: ignore[no-untyped-def]
    """Each robot's cell, floor(xy / cell) as numpy's grid takes it (counted from the least),
    and a counting sort of the robots by bucket: bucket b's robots are
    ``items[start[b]:start[b + 1]]``, and row p of ``sorted_rows`` (N, 5) holds robot
    items[p]'s x, y, radius and cell (as floats, exact), so that a bucket's robots lie side by
    side. The table's stride; 0 where a centre is not finite or too far."""
    n = xy.shape[0]
    mask = start.shape[0] - 2
    low_x = low_y = np.int64(0)
    high_x = np.int64(0)
    for a in range(n):
        qx = xy[a, 0] / cell
        qy = xy[a, 1] / cell
        if not (abs(qx) < GRID_CELLS and abs(qy) < GRID_CELLS):  # NaN fails too
            return 0
        cx[a] = math.floor(qx)
        cy[a] = math.floor(qy)
        if a == 0 or cx[a] < low_x:
            low_x = cx[a]
        if a == 0 or cx[a] > high_x:
            high_x = cx[a]
        if a == 0 or cy[a] < low_y:
            low_y = cy[a]
    stride = ((high_x - low_x + 1) | 1) & mask  # odd, as the mask keeps the lowest bit
    for a in range(n):
        cx[a] -= low_x
        cy[a] -= low_y
        start[_cell_bucket(cx[a], cy[a], stride, mask) + 1] += 1
    for b in range(mask + 1):
        start[b + 1] += start[b]
    fill = start[:-1].copy()
    for a in range(n):
        b = _cell_bucket(cx[a], cy[a], stride, mask)
        p = fill[b]
        fill[b] += 1
        items[p] = a
        sorted_rows[p, 0] = xy[a, 0]
        sorted_rows[p, 1] = xy[a, 1]
        sorted_rows[p, 2] = radius[a]
        sorted_rows[p, 3] = cx[a]
        sorted_rows[p, 4] = cy[a]
    return stride


@jit
def _close_contacts(cell, stride, start, items, rows, ti, tj):  # type: ignore[no-untyped-def]
    """Over every pair in the same or adjacent cells and closer than ``cell`` (each once), the
    least distance and the pairs (i < j) closer than their radii, as many as ``ti`` holds
    written; how many there are. The robots are taken in bucket order (``_bin_cells``), so the
    buckets a robot looks in are mostly the last robot's, in cache."""
    mask = start.shape[0] - 2
    low = math.inf
    count = 0
    near = NEAR_SQUARED * cell * cell
    for p in range(rows.shape[0]):
        px, py, pr = rows[p, 0], rows[p, 1], rows[p, 2]
        pcx, pcy = np.int64(rows[p, 3]), np.int64(rows[p, 4])
        # Half of the cell's neighbourhood, the cell itself first, as
        # fctl.sensing.grid.adjacent_pairs takes it: every pair of adjacent cells once.
        for dx in range(2):
            for dy in range(-dx, 2):
                wx = pcx + dx
                wy = pcy + dy
                slot = _cell_bucket(wx, wy, stride, mask)
                for q in range(start[slot], start[slot + 1]):
                    if rows[q, 3] != wx or rows[q, 4] != wy or (dx == 0 and dy == 0 and q <= p):
                        continue
                    # numpy's pair (i < j) and its xy[i] - xy[j] (the negation, exact, of the other)
                    i, j = items[p], items[q]
                    ex, ey = px - rows[q, 0], py - rows[q, 1]
                    if i > j:
                        i, j, ex, ey = j, i, -ex, -ey
                    # The pair can matter only if it may lower the least distance so far or
                    # touch: else its square is well above both (and no hypot is needed).
                    reach = pr + rows[q, 2]  # radius[i] + radius[j]: a sum is the same either way
                    square = ex * ex + ey * ey
                    if square > near or (square > NEAR_SQUARED * low * low and square > NEAR_SQUARED * reach * reach):
                        continue
                    d = math.hypot(ex, ey)
                    if not d < cell:
                        continue
                    if d < low:
                        low = d
                    if d < reach:
                        if count < ti.shape[0]:
                            ti[count] = i
                            tj[count] = j
                        count += 1
    return low, count


def grid_contacts(xy, cell, radius):  # type: ignore[no-untyped-def]
    """safety.close_pairs(xy, cell) of a large team and its touching pairs (closer than
    radius[i] + radius[j]; ``radius`` (N,)): the least distance of the close pairs (inf: none)
    and the touching pairs (i < j, in no particular order); None where a centre is not finite
    or lies too far out (then numpy's grid decides, as it does)."""
    n = xy.shape[0]
    size = 16
    while size < 2 * n:
        size *= 2
    cx, cy = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
    start, items, rows = np.zeros(size + 1, dtype=np.int64), np.empty(n, dtype=np.int64), np.empty((n, 5))
    stride = _bin_cells(xy, cell, radius, cx, cy, start, items, rows)
    if stride == 0:
        return None
    room = n  # a second pass only for a crowd with more contacts than robots
    while True:
        ti, tj = np.empty(room, dtype=np.int64), np.empty(room, dtype=np.int64)
        low, count = _close_contacts(cell, stride, start, items, rows, ti, tj)
        if count <= room:
            return low, ti[:count], tj[:count]
        room = count


# -- fctl.engine.safety._clearances of a run alone: the exact clearances merged ------------------------
@jit
def _merge_clearances(bound, floor, exact, radius, min_obstacle, clearance, touching):  # type: ignore[no-untyped-def]
    # The robots with bound < floor have ``exact`` (their signed distances, in order) less their
    # radius, the others their bound; the run's closest obstacle distance is lowered to the least
    # of the exact ones as np.min and safety._lower would (a NaN among them: not lowered). False
    # where that least is a zero, whose sign depends on numpy's min: min_obstacle is left alone.
    low = np.inf
    nan = False
    j = 0
    for p in range(bound.shape[0]):
        if bound[p] < floor[p]:
            c = exact[j] - radius[p]
            j += 1
            clearance[p] = c
            if c != c:
                nan = True
            elif c < low:
                low = c
        else:
            clearance[p] = bound[p]
        touching[p] = clearance[p] < 0.0
    if nan:
        return True
    if low == 0.0:
        return False
    if low < min_obstacle[0]:
        min_obstacle[0] = low
    return True


@jit
def clearances_one(xy, aabb, radius, floor, a, b, first, min_obstacle, bound, clearance, touching):  # type: ignore[no-untyped-def]
    """safety._clearances of a run alone in a world of polygons (no cylinders), in one call:
    obstacle_bounds into ``bound``; where none is below its floor, 0 (nothing else written);
    else each robot below its floor gets its signed distance (polygon_distance) less its
    radius, merged as merge_clearances does: 1, or 2 where it left min_obstacle to numpy's min."""
    if not _obstacle_bounds(xy, aabb, radius, floor, bound):
        return 0
    exact = np.empty(xy.shape[0])
    j = 0
    for p in range(xy.shape[0]):
        if bound[p] < floor[p]:
            exact[j] = polygon_distance_one(xy[p, 0], xy[p, 1], a, b, first)
            j += 1
    return 1 if _merge_clearances(bound, floor, exact, radius, min_obstacle, clearance, touching) else 2


def merge_clearances(bound, floor, exact, radius, min_obstacle):  # type: ignore[no-untyped-def]
    """safety._clearances of a run alone after its signed distances: clearance, touching, and
    whether min_obstacle (1,) was lowered here (False: numpy's min decides it, a zero's sign)."""
    clearance, touching = np.empty(bound.shape[0]), np.empty(bound.shape[0], dtype=np.bool_)
    decided = _merge_clearances(bound, floor, exact, radius, min_obstacle, clearance, touching)
    return clearance, touching, decided


# -- fctl.drives.diffdrive ---------------------------------------------------------------------------
@jit
def _saturate_rows(v, omega, v_prev, omega_prev, dt, limits, v_out, w_out):  # type: ignore[no-untyped-def]
    _saturate(v, omega, v_prev, omega_prev, dt, limits[0], limits[1], limits[2], limits[3], limits[4], limits[5], limits[6], v_out, w_out)


def saturate_rows(v, omega, v_prev, omega_prev, dt, limits):  # type: ignore[no-untyped-def]
    """``saturate`` with its seven limits the rows of one (7, N) array (diffdrive.LIMITS' order):
    a call with fewer arguments, which is most of its cost on a small team."""
    v_out, w_out = np.empty(v.shape[0]), np.empty(v.shape[0])
    _saturate_rows(v, omega, v_prev, omega_prev, dt, limits, v_out, w_out)
    return v_out, w_out


# -- fctl.scenario.world.World.signed_distance --------------------------------------------------
@jit
def polygon_distance_one(px, py, a, b, first):  # type: ignore[no-untyped-def]
    # One point's signed distance to the nearest outline; also clearances_one's.
    count, groups = a.shape[0], first.shape[0]
    best = math.inf
    for g in range(groups):
        end = first[g + 1] if g + 1 < groups else count
        nearest = math.inf
        crossings = 0
        for k in range(first[g], end):
            ax, ay, bx, by = a[k, 0], a[k, 1], b[k, 0], b[k, 1]
            ex = bx - ax
            ey = by - ay
            length2 = _maximum(ex * ex + ey * ey, 1e-300)
            t = _minimum(_maximum(((px - ax) * ex + (py - ay) * ey) / length2, 0.0), 1.0)  # np.clip
            nearest = _minimum(nearest, math.hypot(px - (ax + t * ex), py - (ay + t * ey)))
            straddles = (ay > py) != (by > py)
            if straddles and px < ax + (py - ay) * ex / ey:
                crossings += 1
        best = _minimum(best, -nearest if crossings % 2 == 1 else nearest)
    return best


@jit
def _polygon_distance(pts, a, b, first, out):  # type: ignore[no-untyped-def]
    for p in range(pts.shape[0]):
        out[p] = polygon_distance_one(pts[p, 0], pts[p, 1], a, b, first)


def polygon_distance(pts, a, b, first):  # type: ignore[no-untyped-def]
    """fctl.scenario.world._polygon_distance: each point's signed distance to the nearest
    polygon outline (negative inside, by the even-odd rule), the same operations per edge."""
    out = np.empty(pts.shape[0])
    _polygon_distance(np.ascontiguousarray(pts, dtype=np.float64), a, b, np.asarray(first, dtype=np.int64), out)  # intp is int64 here: no copy a check
    return out
