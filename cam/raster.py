"""Raster finish: parallel drop-cutter passes over a mesh.

Entry points
------------
raster_finish(surface, tool, *, stepover, angle=0.0, pattern="ZIGZAG", climb=None, sampling=0.2,
              tolerance=0.01, min_spacing=None, stock=None, boundary=None,
              stock_to_leave=0.0, min_z=None, max_z=None, safe_z=None, link=True,
              name="Raster finish", threads=0, progress=None, cancel=None) -> Toolpath

raster_operation(inputs, tool, params, progress=None, cancel=None) -> Toolpath
    The cam.operations.compute() adapter: inputs is an OperationInputs
    (vertices, triangles, boundary loops, stock box), params the operation's
    settings (stepover, sampling, tolerance, raster_angle, pattern, climb,
    stock_to_leave, limit_depth, min_z, max_z).

How a raster is made
--------------------
1. Region: the cutter location (the tool's axis) stays inside the stock
   rectangle (xmin, ymin, xmax, ymax) when one is given and inside the
   boundary loops when they are given (even-odd: a loop inside another is a
   hole); with both, inside both. With neither, the surface's XY bounds are
   the region.
2. Lines: in a frame turned by `angle` degrees from +X, parallel lines
   `stepover` apart (evenly spread so the first and last lie on the region's
   extremes, never more than stepover apart) are cut by the region's outline
   into intervals: a line that leaves the region and comes back becomes
   several passes, the part outside is cut off (slivers shorter than
   min_spacing, at corners, are dropped).
3. Sampling: each interval is sampled at most `sampling` apart, both ends
   included, and the cutter is dropped there (one engine call for all).
4. Refinement: for every segment between neighbouring samples the cutter is
   dropped at the midpoint; if the tip there is more than `tolerance` off the
   straight line between the ends, the midpoint is inserted and both halves
   are checked again, until every segment is within tolerance or its halves
   would be shorter than `min_spacing` (default sampling / 32).
5. Heights: stock to leave uses the grown cutter of cam.cutters.offset_cutter
   (the tool's tip is lifted above the grown cutter's drop height); then
   min_z and max_z clamp the tip. Where no triangle is under the cutter,
   `off_model` decides: SKIP (the default) leaves those points out and splits
   the pass there, STOCK_TOP holds the tip at the stock top, FLOOR sends it
   to floor_z (default min_z or the surface's lowest point). Refinement
   locates the model's edge to min_spacing in every mode.
   max_z lowers the tip where the model is higher: use it for a band below a
   height, knowing the model above it is cut flat there.
6. Order: zig-zag reverses every other line (and the order of its passes).
   One-way runs all passes along +angle, or, with `climb` given, the way
   cam.direction says: the lines follow each other to the left of +angle, so
   the uncut material (the next lines) is on a pass's left along +angle;
   climb with an M3 spindle runs them along -angle.
7. Links (zig-zag, link=True): where a pass ends and the next line's pass
   starts at most 3 stepovers away, and the straight XY segment between them
   stays inside the region, the tool stays down: the segment is sampled,
   dropped and refined like a pass, and its points lead the next pass, which
   is marked `linked` (a feed move from the previous end, no retract). Other
   passes are reached by a retract to safe_z.
"""
from __future__ import annotations

import math
from typing import Any, Callable, Sequence

import numpy as np

import intaglio_native as ig

from . import direction as cut_direction
from .cutters import offset_cutter
from .layers import checked_inputs, depth_safe
from .params import MAX_POINTS, number, within_budget
from .toolpath import Pass, Toolpath
from .tools import Tool

PATTERNS = ("ZIGZAG", "ONE_WAY")
OFF_MODEL = ("SKIP", "STOCK_TOP", "FLOOR")

# Lines exactly on the region's extremes are nudged this far inside, so a
# line along an outline edge still meets the region.
_EDGE_NUDGE = 1e-7


def _finite(name: str, value: float, positive: bool = False) -> float:
    return number("raster", name, value, positive)


def _as_loops(boundary: Sequence[np.ndarray] | None) -> list[np.ndarray]:
    loops = []
    if boundary is None:
        return loops
    if isinstance(boundary, np.ndarray) and boundary.ndim == 2:
        boundary = [boundary]
    for i, loop in enumerate(boundary):
        a = np.asarray(loop, dtype=np.float64)
        if a.ndim != 2 or a.shape[1] != 2:
            raise ValueError(f"raster: boundary loop {i} must have shape (K, 2), got {a.shape}")
        if not np.isfinite(a).all():
            bad = int(np.flatnonzero(~np.isfinite(a).all(axis=1))[0])
            raise ValueError(f"raster: boundary loop {i} point {bad} is not finite")
        if len(a) > 1 and np.array_equal(a[0], a[-1]):
            a = a[:-1]  # closed explicitly: the closing edge is implied anyway
        if len(a) < 3:
            raise ValueError(f"raster: boundary loop {i} has {len(a)} distinct points; a closed loop needs 3")
        loops.append(a)
    return loops


def _rotate(xy: np.ndarray, c: float, s: float) -> np.ndarray:
    """World XY -> raster frame (u along the passes, v across)."""
    return np.stack([xy[:, 0] * c + xy[:, 1] * s, -xy[:, 0] * s + xy[:, 1] * c], axis=1)


def _unrotate(u: np.ndarray, v: float, c: float, s: float) -> np.ndarray:
    return np.stack([u * c - v * s, u * s + v * c], axis=1)


def _crossings(edges_a: np.ndarray, edges_b: np.ndarray, v: float) -> np.ndarray:
    """Sorted u of the crossings of line v with edges a->b (half-open in v: even-odd safe)."""
    va, vb = edges_a[:, 1], edges_b[:, 1]
    hit = (va > v) != (vb > v)
    if not hit.any():
        return np.empty(0)
    a, b = edges_a[hit], edges_b[hit]
    t = (v - a[:, 1]) / (b[:, 1] - a[:, 1])
    return np.sort(a[:, 0] + t * (b[:, 0] - a[:, 0]))


def _intervals(crossings: np.ndarray) -> list[tuple[float, float]]:
    return [(float(crossings[i]), float(crossings[i + 1])) for i in range(0, len(crossings) - 1, 2)]


def _intersect(a: list[tuple[float, float]], b: list[tuple[float, float]]) -> list[tuple[float, float]]:
    out, i, j = [], 0, 0
    while i < len(a) and j < len(b):
        lo, hi = max(a[i][0], b[j][0]), min(a[i][1], b[j][1])
        if lo < hi:
            out.append((lo, hi))
        if a[i][1] < b[j][1]:
            i += 1
        else:
            j += 1
    return out


class _Region:
    """Even-odd inside test for the raster region (rectangle and loops), with a tolerance."""

    def __init__(self, rect: tuple[float, float, float, float], loops: list[np.ndarray], tol: float):
        self.rect = rect
        self.tol = tol
        if loops:
            self.a = np.concatenate(loops)
            self.b = np.concatenate([np.roll(loop, -1, axis=0) for loop in loops])
        else:
            self.a = self.b = None

    def contains(self, xy: np.ndarray) -> np.ndarray:
        x, y = xy[:, 0], xy[:, 1]
        xmin, ymin, xmax, ymax = self.rect
        t = self.tol
        ok = (x >= xmin - t) & (x <= xmax + t) & (y >= ymin - t) & (y <= ymax + t)
        if self.a is None:
            return ok
        a, b = self.a[None, :, :], self.b[None, :, :]
        px, py = x[:, None], y[:, None]
        straddle = (a[..., 1] > py) != (b[..., 1] > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = a[..., 0] + (py - a[..., 1]) / (b[..., 1] - a[..., 1]) * (b[..., 0] - a[..., 0])
        inside = (np.count_nonzero(straddle & (px < xc), axis=1) % 2) == 1
        # on an outline (within tol) counts as inside
        d = b - a
        dd = np.maximum((d ** 2).sum(axis=2), 1e-300)
        w = np.stack([px - a[..., 0], py - a[..., 1]], axis=2)
        tt = np.clip((w * d).sum(axis=2) / dd, 0.0, 1.0)
        near = (np.hypot(w[..., 0] - tt * d[..., 0], w[..., 1] - tt * d[..., 1]) <= t).any(axis=1)
        return ok & (inside | near)


class _Progress:
    """Maps the engine calls' fractions onto one 0..1 for the caller."""

    def __init__(self, callback: Callable[[float], Any] | None):
        self.callback = callback
        self.base, self.span = 0.0, 0.6

    def stage(self) -> Callable[[float], Any] | None:
        if self.callback is None:
            return None
        base, span, cb = self.base, self.span, self.callback
        self.base, self.span = base + span, (1.0 - base - span) * 0.5
        return lambda f: cb(base + span * f)


def refine_drops(us: list[np.ndarray], zs: list[np.ndarray], flags: list[np.ndarray],
                 xy_of: Callable[[int, np.ndarray], np.ndarray],
                 heights: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
                 tolerance: float, min_spacing: float) -> None:
    """Step 4, for any pieces sampled along a parameter: us[k] (increasing), zs[k] the tip heights
    there and flags[k] a per-sample flag (off the model), xy_of(k, u) the XY of piece k at u and
    heights(xy) -> (z, flag) the drop. Where the drop at a segment's midpoint is more than
    `tolerance` off the straight line between its ends, the midpoint is inserted and both halves
    are checked again, down to halves of min_spacing; one engine call per round over all pieces.
    Updates the three lists in place."""
    check = [(np.diff(u) * 0.5) >= min_spacing for u in us]  # segments still to check
    while any(ch.any() for ch in check):
        mids, owners = [], []
        for k, (u, ch) in enumerate(zip(us, check)):
            if ch.any():
                idx = np.flatnonzero(ch)
                mids.append(xy_of(k, 0.5 * (u[idx] + u[idx + 1])))
                owners.append((k, idx))
        zm_all, om_all = heights(np.concatenate(mids))
        offs = 0
        for k, idx in owners:
            u, z = us[k], zs[k]
            zm = zm_all[offs:offs + len(idx)]
            om = om_all[offs:offs + len(idx)]
            offs += len(idx)
            off = np.abs(zm - 0.5 * (z[idx] + z[idx + 1])) > tolerance
            new_check = np.zeros(len(u) - 1, dtype=bool)
            if off.any():
                ins = idx[off]
                us[k] = np.insert(u, ins + 1, 0.5 * (u[ins] + u[ins + 1]))
                zs[k] = np.insert(z, ins + 1, zm[off])
                flags[k] = np.insert(flags[k], ins + 1, om[off])
                # both halves of every split segment are checked next round
                half_ok = (0.5 * (u[ins + 1] - u[ins]) * 0.5) >= min_spacing
                new_check = np.zeros(len(us[k]) - 1, dtype=bool)
                at = ins + np.arange(len(ins))  # index of the left half after insertion
                new_check[at] = half_ok
                new_check[at + 1] = half_ok
            check[k] = new_check


def raster_finish(
    surface: ig.Surface | tuple[np.ndarray, np.ndarray],
    tool: Tool,
    *,
    stepover: float,
    angle: float = 0.0,
    pattern: str = "ZIGZAG",
    climb: bool | None = None,
    sampling: float = 0.2,
    tolerance: float = 0.01,
    min_spacing: float | None = None,
    stock: Sequence[float] | None = None,
    boundary: Sequence[np.ndarray] | None = None,
    stock_to_leave: float = 0.0,
    min_z: float | None = None,
    max_z: float | None = None,
    safe_z: float | None = None,
    link: bool = True,
    off_model: str = "SKIP",
    floor_z: float | None = None,
    stock_top: float | None = None,
    name: str = "Raster finish",
    threads: int = 0,
    progress: Callable[[float], Any] | None = None,
    cancel: Any = None,
) -> Toolpath:
    """Raster-finish `surface` with `tool`; see the module docstring for the method.

    surface: an intaglio_native.Surface, or (vertices (N,3), triangles (M,3)) arrays in mm.
    stepover: mm between passes (> 0). angle: pass direction, degrees from +X.
    pattern: "ZIGZAG" (alternate directions) or "ONE_WAY".
    climb: one-way only: True climb, False conventional milling (M3), None along +angle.
    sampling: largest mm between drop points along a pass (> 0).
    tolerance: mm the straight moves may be off the dropped heights (> 0).
    min_spacing: smallest mm between points refinement inserts (default sampling / 32).
    stock: (xmin, ymin, xmax, ymax) rectangle the cutter axis stays in (default: the surface's
        XY bounds, unless a boundary is given).
    boundary: closed (K, 2) loops the cutter axis stays inside (even-odd); with stock, inside both.
    stock_to_leave: mm of material left on the model (>= 0).
    min_z, max_z: clamp the tip height (None: no clamp).
    safe_z: rapid height recorded in the toolpath (default 5 mm above the highest cut point);
        it must be above every cut point.
    link: zig-zag only: join neighbouring passes along the surface where that is short and
        stays inside the region (linked passes); False retracts between all passes.
    off_model: where the cutter has no triangle under it (outside the model's footprint, inside
        the region): "SKIP" (default: no cut there; the passes end at the model's edge),
        "STOCK_TOP" (the tip stays at stock_top, default the model's highest point: over uncut
        stock it only touches the top) or "FLOOR" (the tip goes down to floor_z, default min_z or
        the model's lowest point: the background is cut flat; combine it with a maximum depth of
        cut, cam.layers, so it is reached in layers).
    threads, progress, cancel: as for intaglio_native.drop_cutter (progress is 0..1 over the whole job).
    Returns a Toolpath (kind "RASTER") whose passes hold (N, 3) cutter-tip points in mm; it is
    empty when the region misses the lines entirely. Raises ValueError naming bad input;
    intaglio_native.Cancelled when cancelled.
    """
    if pattern not in PATTERNS:
        raise ValueError(f"raster: unknown pattern {pattern!r} (expected one of {', '.join(PATTERNS)})")
    stepover = _finite("stepover", stepover, positive=True)
    sampling = _finite("sampling", sampling, positive=True)
    tolerance = _finite("tolerance", tolerance, positive=True)
    angle = _finite("angle", angle)
    min_spacing = sampling / 32.0 if min_spacing is None else _finite("min_spacing", min_spacing, positive=True)
    stock_to_leave = _finite("stock_to_leave", stock_to_leave)
    if stock_to_leave < 0:
        raise ValueError(f"raster: stock_to_leave must not be negative, got {stock_to_leave:g} mm")
    if min_z is not None:
        min_z = _finite("min_z", min_z)
    if max_z is not None:
        max_z = _finite("max_z", max_z)
    if min_z is not None and max_z is not None and min_z > max_z:
        raise ValueError(f"raster: min_z {min_z:g} mm is above max_z {max_z:g} mm")

    if not isinstance(surface, ig.Surface):
        vertices, triangles = surface
        surface = ig.Surface(np.asarray(vertices, dtype=np.float64), np.asarray(triangles))
    if surface.triangle_count == 0:
        raise ValueError("raster: the surface has no usable triangles")
    cutter, lift = offset_cutter(tool, stock_to_leave)
    bounds = surface.bounds

    loops = _as_loops(boundary)
    if stock is None:
        if loops:
            # the boundary alone decides: a rectangle around it clips nothing
            pts = np.concatenate(loops)
            pad = 1.0 + float(np.abs(pts).max()) * 1e-6
            stock = (pts[:, 0].min() - pad, pts[:, 1].min() - pad, pts[:, 0].max() + pad, pts[:, 1].max() + pad)
        else:
            stock = (bounds[0, 0], bounds[0, 1], bounds[1, 0], bounds[1, 1])
    stock = tuple(_finite("stock", v) for v in stock)
    if len(stock) != 4:
        raise ValueError(f"raster: stock must be (xmin, ymin, xmax, ymax), got {len(stock)} numbers")
    xmin, ymin, xmax, ymax = stock
    if not (xmin < xmax and ymin < ymax):
        raise ValueError(f"raster: stock rectangle ({xmin:g}, {ymin:g})-({xmax:g}, {ymax:g}) is empty")

    c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
    rect = _rotate(np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]]), c, s)
    rect_edges = (rect, np.roll(rect, -1, axis=0))
    if loops:
        rloops = [_rotate(loop, c, s) for loop in loops]
        loop_a = np.concatenate(rloops)
        loop_b = np.concatenate([np.roll(r, -1, axis=0) for r in rloops])
        allpts = np.concatenate([rect, loop_a])
        vlo = max(rect[:, 1].min(), loop_a[:, 1].min())
        vhi = min(rect[:, 1].max(), loop_a[:, 1].max())
    else:
        allpts = rect
        vlo, vhi = rect[:, 1].min(), rect[:, 1].max()
    scale = max(1.0, float(np.abs(allpts).max()))

    toolpath = Toolpath(name=name, tool=tool, passes=[], safe_z=5.0, kind="RASTER",
                        empty_reason="the stock and the boundary leave no room for a pass")
    if not vlo < vhi:
        return toolpath
    n_lines = max(1, math.ceil((vhi - vlo) / stepover - 1e-9))
    u_span = float(np.ptp(allpts[:, 0]))  # the lines' length, at most
    within_budget("raster", (n_lines + 1) * (u_span / sampling + 1), MAX_POINTS, "drop points",
                  f"{n_lines + 1} passes {stepover:g} mm apart, sampled every {sampling:g} mm: raise the stepover "
                  "or the sampling")
    vs = np.linspace(vlo, vhi, n_lines + 1)
    nudge = _EDGE_NUDGE * scale
    vs[0] += nudge
    vs[-1] -= nudge

    # pieces: straight XY runs origin + u * direction, sampled at u; lines first
    origins: list[np.ndarray] = []
    dirs: list[np.ndarray] = []
    us: list[np.ndarray] = []
    line_of: list[int] = []
    along = np.array([c, s])
    for li, v in enumerate(vs):
        ivs = _intervals(_crossings(*rect_edges, v))
        if loops:
            ivs = _intersect(ivs, _intervals(_crossings(loop_a, loop_b, v)))
        for u0, u1 in ivs:
            if u1 - u0 < min_spacing:
                continue  # a sliver at a corner: nothing to cut along
            n = max(1, math.ceil((u1 - u0) / sampling - 1e-9))
            origins.append(np.array([-v * s, v * c]))
            dirs.append(along)
            us.append(np.linspace(u0, u1, n + 1))
            line_of.append(li)
    if not us:
        return toolpath
    n_lines_pieces = len(us)

    # cutting order: zig-zag reverses odd lines (and the order of their passes)
    one_way_back = climb is not None and cut_direction.runs_reversed(cut_direction.LEFT, climb)
    order: list[tuple[int, bool]] = []
    i = 0
    while i < n_lines_pieces:
        j = i
        while j < n_lines_pieces and line_of[j] == line_of[i]:
            j += 1
        backwards = line_of[i] % 2 == 1 if pattern == "ZIGZAG" else one_way_back
        group = [(k, True) for k in reversed(range(i, j))] if backwards else [(k, False) for k in range(i, j)]
        order.extend(group)
        i = j

    def end_xy(k: int, at_start: bool) -> np.ndarray:
        u = us[k][0] if at_start else us[k][-1]
        return origins[k] + u * dirs[k]

    region = _Region((xmin, ymin, xmax, ymax), loops, 1e-6 * scale)
    # zig-zag links: from a pass's end to the next line's pass start, along the
    # surface, when short and inside the region (checked again after refinement)
    link_before: dict[int, int] = {}  # position in order -> link piece
    if pattern == "ZIGZAG" and link:
        for pos in range(1, len(order)):
            (ka, ra), (kb, rb) = order[pos - 1], order[pos]
            if abs(line_of[ka] - line_of[kb]) != 1:
                continue
            a, b = end_xy(ka, at_start=ra), end_xy(kb, at_start=not rb)
            length = float(np.hypot(*(b - a)))
            if not (0 < length <= 3 * stepover + 1e-9):
                continue
            n = max(1, math.ceil(length / sampling - 1e-9))
            u = np.linspace(0.0, length, n + 1)
            if not region.contains(a + u[:, None] * ((b - a) / length)).all():
                continue
            link_before[pos] = len(us)
            origins.append(a)
            dirs.append((b - a) / length)
            us.append(u)
            line_of.append(-1)

    if off_model not in OFF_MODEL:
        raise ValueError(f"raster: unknown off_model {off_model!r} (expected one of {', '.join(OFF_MODEL)})")
    floor = _finite("floor_z", floor_z) if floor_z is not None else (
        min_z if min_z is not None else float(bounds[0, 2]))
    top_z = _finite("stock_top", stock_top) if stock_top is not None else float(bounds[1, 2])
    # Where no triangle is under the cutter: FLOOR and SKIP use the floor (SKIP so that
    # refinement still finds the model's edge, then drops those points), STOCK_TOP the top.
    off_z = top_z if off_model == "STOCK_TOP" else floor
    stages = _Progress(progress)

    def heights(points_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        z = ig.drop_cutter(surface, cutter, points_xy, threads=threads,
                           progress=stages.stage(), cancel=cancel) + lift
        off = ~np.isfinite(z)
        if min_z is not None:
            z = np.maximum(z, min_z)
        if max_z is not None:
            z = np.minimum(z, max_z)
        z[off] = off_z
        return z, off

    def xy_of(k: int, u: np.ndarray) -> np.ndarray:
        return origins[k] + u[:, None] * dirs[k]

    # initial samples, all pieces in one engine call
    z_all, off_all = heights(np.concatenate([xy_of(k, u) for k, u in enumerate(us)]))
    zs, outs, offs = [], [], 0
    for u in us:
        zs.append(z_all[offs:offs + len(u)])
        outs.append(off_all[offs:offs + len(u)])
        offs += len(u)

    refine_drops(us, zs, outs, xy_of, heights, tolerance, min_spacing)

    out: list[Pass] = []
    for pos, (k, rev) in enumerate(order):
        pts = np.column_stack([xy_of(k, us[k]), zs[k]])
        off = outs[k]
        if rev:
            pts, off = pts[::-1], off[::-1]
        linked = False
        lk = link_before.get(pos)
        if lk is not None:
            link_xy = xy_of(lk, us[lk])
            if region.contains(link_xy).all():
                # the link's inner points lead into the pass; its ends are the
                # previous pass's end and this pass's start
                pts = np.concatenate([np.column_stack([link_xy, zs[lk]])[1:-1], pts])
                off = np.concatenate([outs[lk][1:-1], off])
                linked = True
        if off_model != "SKIP" or not off.any():
            out.append(Pass(points=pts, linked=linked))
            continue
        # SKIP: the runs over the model become passes of their own
        edges = np.flatnonzero(np.diff(np.concatenate([[0], (~off).astype(np.int8), [0]])))
        for a, b in zip(edges[::2], edges[1::2]):
            out.append(Pass(points=pts[a:b], linked=linked and a == 0))
    if not out:
        raise ValueError("raster: the model is under none of the passes (the cutter never has a surface "
                         "under it inside the region)")
    toolpath.passes, toolpath.empty_reason = out, ""
    top = max(float(p.points[:, 2].max()) for p in out)
    if safe_z is None:
        toolpath.safe_z = top + 5.0
    else:
        safe_z = _finite("safe_z", safe_z)
        if safe_z <= top:
            raise ValueError(f"raster: safe_z {safe_z:g} mm is not above the highest cut point {top:g} mm")
        toolpath.safe_z = safe_z
    return toolpath


def axis_rect(lo: np.ndarray, hi: np.ndarray, tool: Tool) -> tuple[float, float, float, float] | None:
    """The rectangle the tool's axis may take over the stock box lo..hi: the stock's footprint grown
    by the tool's radius, since the tool cuts up to its radius beyond its axis (a tool whose axis
    stayed on the stock could not reach the stock beside a wall). None when the box has no XY extent."""
    if not (hi[0] > lo[0] and hi[1] > lo[1]):
        return None
    r = tool.radius
    return (float(lo[0]) - r, float(lo[1]) - r, float(hi[0]) + r, float(hi[1]) + r)


def raster_operation(inputs: Any, tool: Tool, params: dict[str, Any],
                     progress: Callable[[float], Any] | None = None, cancel: Any = None) -> Toolpath:
    """cam.operations.compute() entry point for the RASTER kind.

    inputs: OperationInputs (vertices, triangles, boundary loops, stock_min/stock_max: the axis
    stays within the tool's radius of the stock, axis_rect; a stock box with no XY extent means
    "the surface's bounds"). params: stepover, sampling, tolerance,
    raster_angle, pattern, climb (one-way passes: default True), stock_to_leave, limit_depth, min_z,
    max_z, off_model, floor_z (missing
    keys get raster_finish's defaults; min_z/max_z apply only when limit_depth is true), and
    max_depth_of_cut (mm, default the tool's diameter): the finish is cut in layers against the
    stock the earlier operations left (inputs.previous_toolpaths), see cam.layers.
    """
    checked_inputs(inputs, tool, params, "raster")  # bad stock or depth fails before any work
    lo = np.asarray(inputs.stock_min, dtype=np.float64)
    hi = np.asarray(inputs.stock_max, dtype=np.float64)
    stock = axis_rect(lo, hi, tool)
    limit = bool(params.get("limit_depth", False))
    toolpath = raster_finish(
        (inputs.vertices, inputs.triangles),
        tool,
        stepover=params.get("stepover", 0.5),
        angle=params.get("raster_angle", 0.0),
        pattern=params.get("pattern", "ZIGZAG"),
        climb=bool(params.get("climb", True)),
        sampling=params.get("sampling", 0.2),
        tolerance=params.get("tolerance", 0.01),
        stock=stock,
        boundary=list(inputs.boundary) or None,
        stock_to_leave=params.get("stock_to_leave", 0.0),
        min_z=params.get("min_z") if limit else None,
        max_z=params.get("max_z") if limit else None,
        off_model=params.get("off_model", "SKIP"),
        floor_z=params.get("floor_z"),
        stock_top=float(hi[2]) if hi[2] > lo[2] else None,
        name=params.get("name", "Raster finish"),
        progress=None if progress is None else (lambda f: progress(0.7 * f)),
        cancel=cancel,
    )
    return depth_safe(toolpath, inputs, params, "raster", progress=None if progress is None else
                      (lambda f: progress(0.7 + 0.3 * f)), cancel=cancel)
