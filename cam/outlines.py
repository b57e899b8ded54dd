"""Outline regions for the 2D operations (bpy-free).

The 2D operations (profile, pocket, V-carve) work on the even-odd region of
closed XY loops: a loop inside an even number of others bounds material, one
inside an odd number bounds a hole. `region()` hands the raw loops to the
engine, which cleans them (repeated points, zero-length segments, spikes,
collinear points), rejects crossings and touches with a ValueError naming the
loop and the point, orients them (material on the left: outer loops
counter-clockwise, holes clockwise) and builds their Voronoi diagram once, for
every offset and V-carve query that follows. Given the operation's tolerance,
it first thins runs of points sampled far more densely than that (simplify_loop),
so the work follows the outline's shape, not its point count.

Also here: the shared Z bookkeeping, one rule for every 2D operation (top_z):
cut depths are measured down from the outlines' own plane, their points' Z
when the loops carry it; loops given in XY only lie at the stock top (or at
z = 0 when the stock is not given).
"""
from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from .loops2d import inside_even_odd, xy_loops
from .params import MAX_LEVELS, within_budget


def engine():
    import intaglio_native

    return intaglio_native


def region(loops: Sequence[Any], progress=None, cancel=None, tolerance: float | None = None, names=None):
    """An intaglio_native.OutlineRegion of loops that do not cross (cleaned, nested even-odd,
    with its diagram); outline_region() first applies a fill rule to what the user drew.

    With a tolerance, over-sampled runs of points are first thinned (simplify_loop): a
    curve of 100,000 points then costs what its shape needs (a 40 mm circle keeps a few
    hundred), while outlines sampled at the tolerance are used exactly.
    Should the thinned loops touch or cross where the given ones do not, the given ones
    are used as they are. `names` (one per loop) replace loop numbers in the engine's errors.
    """
    given = xy_loops(loops)
    if tolerance is not None:
        simple = [simplify_loop(L, tolerance) for L in given]
        if sum(map(len, simple)) < sum(map(len, given)):
            try:
                return engine().OutlineRegion(simple, progress=progress, cancel=cancel)
            except ValueError:
                pass
    try:
        return engine().OutlineRegion(given, progress=progress, cancel=cancel)
    except ValueError as exc:
        if names is None:
            raise
        raise ValueError(_named(str(exc), names)) from None


def outline_region(inputs, params: dict, progress=None, cancel=None, tolerance: float | None = None):
    """The OutlineRegion of what the operation's outlines fill (cam.fill): by each loop's
    LoopSource (inputs.loop_sources, from the scene: text nonzero, curves as the operation
    says) or, without sources, by params["fill_rule"] (default NONZERO; AUTO, the scene's choice
    by object type, means NONZERO for loops given without their objects) for all loops."""
    from . import fill

    xy_loops(inputs.loops)  # shapes checked; the Z column rides along
    loops = inputs.loops
    sources = getattr(inputs, "loop_sources", None) or None
    rule = str(params.get("fill_rule", "NONZERO"))
    filled = fill.filled_loops(loops, sources, rule="NONZERO" if rule == "AUTO" else rule)
    names = [filled.name(i) for i in range(len(filled.loops))]
    return region(filled.loops, progress, cancel, tolerance, names=names)


def _named(message: str, names: Sequence[str]) -> str:
    """An engine message with its loop numbers ("loop 3", "loops 1 and 2") replaced by names."""
    import re

    def name(k: str) -> str:
        i = int(k)
        return names[i] if 0 <= i < len(names) else f"loop {k}"

    message = re.sub(r"\bloops (\d+) and (\d+)", lambda m: f"{name(m[1])} and {name(m[2])}", message)
    return re.sub(r"\bloop (\d+)", lambda m: name(m[1]), message)


def simplify_loop(loop: np.ndarray, tolerance: float) -> np.ndarray:
    """A closed (K, 2) loop with its over-sampled runs thinned.

    Only a vertex between two segments shorter than 4 * tolerance may go (sampling a curve
    within the tolerance gives chords that short only on arcs of radius below 2 * tolerance),
    and only while the thinned outline stays within tolerance / 4 of the given one
    (Douglas-Peucker by distance to the chord's segment, which bounds the distance both
    ways); at least 3 vertices stay.
    """
    n = len(loop)
    if n <= 3 or not tolerance > 0:
        return loop
    pts = np.vstack([loop, loop[:1]])  # index n is vertex 0 again
    short = np.hypot(*np.diff(pts, axis=0).T) < 4 * tolerance  # segment i: vertex i -> i + 1
    keep = np.ones(n + 1, dtype=bool)
    keep[1:n] = ~(short[:-1] & short[1:])
    keep[int(np.argmax(np.hypot(*(loop - loop[0]).T)))] = True
    if keep.all():
        return loop
    fixed = np.flatnonzero(keep)
    stack = [(int(a), int(b)) for a, b in zip(fixed[:-1], fixed[1:]) if b - a > 1]
    deviation = 0.25 * tolerance
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        p, d = pts[a], pts[b] - pts[a]
        inner = pts[a + 1:b]
        t = np.clip((inner - p) @ d / max(float(d @ d), 1e-300), 0.0, 1.0)
        gap = np.hypot(*(inner - p - t[:, None] * d).T)
        m = int(np.argmax(gap))
        if gap[m] > deviation:
            keep[a + 1 + m] = True
            stack += [(a, a + 1 + m), (a + 1 + m, b)]
    out = loop[keep[:n]]
    return out if len(out) >= 3 else loop


def top_z(inputs) -> float:
    """The height a 2D operation's depths count down from: the outlines' own plane.

    That is the highest of the outline points' Z when the loops carry it ((K, 3), as the
    scene gives them), so a curve cuts as deep below itself wherever it lies; loops given
    in XY only lie at the stock top (z = 0 when no stock is given).
    """
    heights = [np.asarray(L, dtype=np.float64)[:, 2] for L in inputs.loops if np.shape(L)[1:] == (3,) and len(L)]
    if heights:
        for i, z in enumerate(heights):
            if not np.isfinite(z).all():
                raise ValueError(f"outline loop {i} has a point whose height is not a finite number")
        return float(max(z.max() for z in heights))
    smin = np.asarray(inputs.stock_min, dtype=np.float64)
    smax = np.asarray(inputs.stock_max, dtype=np.float64)
    if smax.shape != (3,) or not np.isfinite(smax).all():
        raise ValueError("the stock's top corner must be three finite numbers")
    if smin.shape == (3,) and np.all(smin == 0) and np.all(smax == 0):
        return 0.0
    return float(smax[2])


def depth_levels(top: float, depth: float, stepdown: float | None) -> list[float]:
    """Z of each cutting level from the top down to top - depth (one level when stepdown is 0/None)."""
    if not depth > 0:
        raise ValueError(f"cut depth must be positive, got {depth:g} mm")
    if not stepdown or stepdown <= 0 or stepdown >= depth:
        return [top - depth]
    within_budget("depth passes", depth / stepdown, MAX_LEVELS, "levels",
                  f"{depth:g} mm deep at a stepdown of {stepdown:g} mm: raise the stepdown")
    n = math.ceil(depth / stepdown - 1e-9)
    return [top - min(depth, k * stepdown) for k in range(1, n + 1)]


def rotate_to_nearest(loop: np.ndarray, point) -> np.ndarray:
    """A closed loop (K, 2) started at its vertex nearest `point`, first point repeated at the end."""
    if point is None:
        k = 0
    else:
        p = np.asarray(point, dtype=np.float64)[:2]
        k = int(np.argmin(np.hypot(loop[:, 0] - p[0], loop[:, 1] - p[1])))
    rolled = np.roll(loop, -k, axis=0)
    return np.vstack([rolled, rolled[:1]])


def with_z(points: np.ndarray, z) -> np.ndarray:
    """(K, 2) points lifted to height z (scalar or (K,) array)."""
    out = np.empty((len(points), 3))
    out[:, :2] = points[:, :2]
    out[:, 2] = z
    return out


# ---- Region difference (for 3D roughing: the boundary minus the model's islands) ----

def _signed_area(loop: np.ndarray) -> float:
    x, y = loop[:, 0], loop[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _crossings(a_loops, f_loops, eps: float):
    """Proper crossings between edges of A and F loops: list of (ia, ea, ta, if_, ef, tf, point).

    Returns None when an edge pair is degenerate (an end point within eps of the other edge,
    or collinear overlap): the caller perturbs and tries again.
    """
    fa = np.concatenate(f_loops)
    fb = np.concatenate([np.roll(L, -1, axis=0) for L in f_loops])
    f_loop = np.concatenate([np.full(len(L), i) for i, L in enumerate(f_loops)])
    f_edge = np.concatenate([np.arange(len(L)) for L in f_loops])
    lo, hi = np.minimum(fa, fb), np.maximum(fa, fb)
    out = []
    for ia, L in enumerate(a_loops):
        for ea in range(len(L)):
            p, q = L[ea], L[(ea + 1) % len(L)]
            near = np.flatnonzero((lo[:, 0] <= max(p[0], q[0]) + eps) & (hi[:, 0] >= min(p[0], q[0]) - eps) &
                                  (lo[:, 1] <= max(p[1], q[1]) + eps) & (hi[:, 1] >= min(p[1], q[1]) - eps))
            if len(near) == 0:
                continue
            c, d = fa[near], fb[near]
            r, s = q - p, d - c
            denom = r[0] * s[:, 1] - r[1] * s[:, 0]
            w = c - p
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (w[:, 0] * s[:, 1] - w[:, 1] * s[:, 0]) / denom
                u = (w[:, 0] * r[1] - w[:, 1] * r[0]) / denom
            # Distances of each end point to the other edge's line, for the degeneracy test.
            lr, ls = np.hypot(*r), np.hypot(s[:, 0], s[:, 1])
            dc = np.abs(r[0] * w[:, 1] - r[1] * w[:, 0]) / max(lr, 1e-300)
            dd = np.abs(r[0] * (d - p)[:, 1] - r[1] * (d - p)[:, 0]) / max(lr, 1e-300)
            with np.errstate(divide="ignore", invalid="ignore"):
                dp = np.abs(s[:, 0] * (p - c)[:, 1] - s[:, 1] * (p - c)[:, 0]) / ls
                dq = np.abs(s[:, 0] * (q - c)[:, 1] - s[:, 1] * (q - c)[:, 0]) / ls
            span_t = (t > -eps / lr) & (t < 1 + eps / lr)
            span_u = (u > -eps / ls) & (u < 1 + eps / ls)
            touching = ((dc < eps) | (dd < eps) | (dp < eps) | (dq < eps)) & span_t & span_u
            if np.any(touching | ((denom == 0) & (np.minimum(dc, dd) < eps))):
                return None
            hit = (denom != 0) & (t > 0) & (t < 1) & (u > 0) & (u < 1)
            for k in np.flatnonzero(hit):
                j = near[k]
                out.append((ia, ea, float(t[k]), int(f_loop[j]), int(f_edge[j]), float(u[k]), p + t[k] * r))
    return out


def _split(loops, cuts):
    """Pieces of closed loops between crossing ids: {loop: [(start id, end id, points)]} plus uncut loops."""
    by_loop: dict[int, list] = {}
    for edge, t, cid, point in cuts:
        by_loop.setdefault(edge[0], []).append((edge[1], t, cid, point))
    pieces, whole = [], []
    for i, L in enumerate(loops):
        marks = sorted(by_loop.get(i, []), key=lambda m: (m[0], m[1]))
        if not marks:
            whole.append(L)
            continue
        for k, (e0, _, c0, p0) in enumerate(marks):
            e1, _, c1, p1 = marks[(k + 1) % len(marks)]
            if k + 1 < len(marks):
                idx = list(range(e0 + 1, e1 + 1))
            else:  # wrap around the loop's start
                idx = list(range(e0 + 1, len(L))) + list(range(0, e1 + 1))
            pts = np.vstack([p0[None, :], L[idx] if idx else np.zeros((0, 2)), p1[None, :]])
            pieces.append((c0, c1, pts))
    return pieces, whole


def region_difference(boundary: Sequence[np.ndarray], islands: Sequence[np.ndarray],
                      eps: float = 1e-9, first_shift: int = 0) -> list[np.ndarray]:
    """Closed loops bounding (even-odd region of `boundary`) minus (even-odd region of `islands`).

    boundary: loops that do not cross each other; islands: loops that do not cross each other
    (the waterline engine's loops), either orientation. The two sets may cross each other
    anywhere. Where an island only touches a boundary edge (a vertex on it, an overlapping
    edge) the boundary is moved by a few nanometres and the difference taken again, so
    the result is exact to that shift (first_shift > 0 starts with a shift: for a caller
    whose region() refused the unshifted result). Returns (K, 2) loops (first point not
    repeated) for region(); empty when nothing remains.
    """
    a0 = [np.asarray(L, dtype=np.float64)[:, :2] for L in boundary]
    f = [np.asarray(L, dtype=np.float64)[:, :2] for L in islands if len(L) >= 3]
    f = [L if _signed_area(L) > 0 else L[::-1] for L in f]  # orient below, by nesting
    for attempt in range(first_shift, first_shift + 8):
        shift = 1e-6 * attempt * np.array([0.7548776662466927, 0.5698402909980532])
        a = [L + shift for L in a0]
        result = _difference_once(a, f, eps, inside_even_odd)
        if result is not None:
            return result
    raise ValueError("the boundary and the model's outline at this level could not be combined "
                     "(they touch along a line in every position tried)")


def _orient_even_odd(loops, inside_even_odd):
    """Loops oriented with their even-odd region on the left (outer CCW, holes CW)."""
    out = []
    for i, L in enumerate(loops):
        others = [M for j, M in enumerate(loops) if j != i]
        depth_odd = bool(others) and inside_even_odd(others, L[:1])[0]
        ccw = _signed_area(L) > 0
        out.append(L if ccw != depth_odd else L[::-1].copy())
    return out


def _difference_once(a, f, eps, inside_even_odd):
    if not f:
        return [L.copy() for L in a]
    a = _orient_even_odd(a, inside_even_odd)
    f = _orient_even_odd(f, inside_even_odd)
    crossings = _crossings(a, f, eps)
    if crossings is None:
        return None
    a_cuts = [((ia, ea), ta, k, pt) for k, (ia, ea, ta, _, _, _, pt) in enumerate(crossings)]
    f_cuts = [((jf, ef), tf, k, pt) for k, (_, _, _, jf, ef, tf, pt) in enumerate(crossings)]
    a_pieces, a_whole = _split(a, a_cuts)
    f_pieces, f_whole = _split(f, f_cuts)
    out = [L for L in a_whole if not inside_even_odd(f, L[:1])[0]]
    out += [L[::-1].copy() for L in f_whole if inside_even_odd(a, L[:1])[0]]

    def probe(pts):
        return 0.5 * (pts[0] + pts[1])

    kept = [(c0, c1, pts) for c0, c1, pts in a_pieces if not inside_even_odd(f, probe(pts)[None, :])[0]]
    # Island pieces inside the boundary bound the difference with the island on their right.
    kept += [(c1, c0, pts[::-1]) for c0, c1, pts in f_pieces if inside_even_odd(a, probe(pts)[None, :])[0]]
    starts = {}
    for piece in kept:
        if piece[0] in starts:
            return None
        starts[piece[0]] = piece
    used = set()
    for c0, _, _ in kept:
        if c0 in used:
            continue
        chain, c = [], c0
        while c not in used:
            if c not in starts:
                return None
            used.add(c)
            _, c_next, pts = starts[c]
            chain.append(pts[:-1])
            c = c_next
        if c != c0:
            return None
        loop = np.concatenate(chain)
        if len(loop) >= 3:
            out.append(loop)
    return out
