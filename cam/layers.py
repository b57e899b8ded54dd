"""Depth-safe finishing: a finish toolpath cut in layers against the rest stock.

Entry points
------------
layer_toolpath(toolpath, stock, max_depth, *, tolerance=0.01, threads=0, cancel=None) -> Toolpath
    `toolpath`'s passes hold the finish heights (tip points on the surface the
    operation wants); `stock` is an intaglio_native.HeightMap of the material
    left before this operation (cam.rest_stock; it is cut here, pass a copy to
    keep it). Returns a new toolpath in which no move cuts deeper than
    max_depth (+ tolerance) into the material the earlier moves left.

depth_safe(toolpath, inputs, params, where, threads=0, progress=None, cancel=None) -> Toolpath
    The adapter the RASTER, WATERLINE, STEEP_SHALLOW, REST and PENCIL kinds share:
    builds the rest stock from inputs.previous_toolpaths (the stock box when
    nothing came before; without a stock box, the model's bounds grown by the
    tool's radius in XY), reads params["max_depth_of_cut"] (mm; missing or
    None: the tool's diameter) and layers the toolpath.

How the layers are made
-----------------------
Let h(x, y) be the drop height of the tool onto the current stock (the tip
height at which it starts to touch material): a tip at z there cuts h - z
deep. Layer 1 runs every pass of the finish, each point at
max(z_finish, h - max_depth): where the stock is within max_depth of the
finish surface that is the finish itself, one pass as without layers; where
it is deeper the tip is held max_depth under the stock. The layer is then cut
into the stock, h is dropped again and layer k + 1 runs the same passes with
the same rule, but only the runs of points that layer k held above their
finish and that still have material above it (h > z_finish + tolerance / 2;
one point more at each end, so a run starts and ends in cleared material),
until every point has been cut at its finish height.

h is the height map's "spread" drop: a column's material is taken to reach
one column spacing around it, because a wall left by an earlier tool (a flat
end mill's terrace) may stand anywhere between two columns; so the depth of
cut is bounded for any material consistent with the map. The spacing is
chosen (layer_resolution) so that this allowance is at most half the max
depth of cut, down to columns 0.1 mm apart, which keeps every layer at least
max_depth / 2 deeper than the one before where it is held above the finish.
The next layer is also never less than max_depth / 2 deeper than the last
(safe: the layer before ran the same point, so no material above it is left
under the tool there). That rule is needed because the spread drop can hold
a point on columns just beyond its own rim that only other passes cut, and
because at the 0.1 mm floor a round tool's near-vertical rim sees a wall
beside it as higher than it is: beside a wall deeper than about the tool's
radius a layer may cut only max_depth / 2. (A 6 mm ball at 1 mm over a
20 mm bump: passes of the same length at a 1.5 mm stepover, 13% shorter at
a 7 mm one, which leaves walls beside every pass, in a tenth of the time of
the 0.03 mm columns the allowance asked for.) So a finish after a roughing
that left little is one layer, and layers never visit cleared ground. A
segment whose midpoint would cut deeper than max_depth + tolerance (h is not
linear between points) gets the midpoint inserted, up to
min(0.05 mm, tolerance)-short segments. A linked pass stays
linked only when the straight feed from the previous pass's end also cuts no
deeper than that (checked every resolution of the stock); pieces of later
layers are linked to the previous piece when it is within two tool diameters
and the straight feed between them stays in cleared stock (it cuts nothing, so
it cannot touch the model under the stock); otherwise the tool retracts.

No plunges inside a pass: where a move would go down more steeply than 40
degrees and end more than 0.3 mm under the material there (a finish following
a steep wall into a groove the tool before could not enter, or down from a
plateau into a layer), its end is raised to the lower of a 40-degree ramp from
the point before and 0.3 mm under the material (the plain drop, so each layer
gets at least that much deeper there); the layers take the rest.

Limits: the depth is measured against the height map (columns at its
resolution); the depth is vertical (a ball entering a wall sideways may take
a wider bite than its vertical depth suggests).
"""
from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

import intaglio_native as ig

from .cutters import engine_cutter
from .params import number, within_budget
from .progress import checkpoint
from .rest_stock import check_stock, cutting_paths, resolution_for, rest_stock
from .toolpath import Pass, Toolpath

_MAX_LAYERS = 500  # deeper than 500 depths of cut is a slip (0.001 typed for 1)
# A move going down more steeply than this (degrees) into material is a plunge, and may end at
# most _PLUNGE_DEPTH (mm) into it: the post's entries ramp, but a finish following a steep wall
# down into what a bigger tool left (a narrow groove the roughing could not enter) dives inside
# its pass. (The replay's limits are 45 degrees and 0.5 mm; the margins are for its own grid.)
_PLUNGE_ANGLE = 40.0
_PLUNGE_DEPTH = 0.3
# The finest column spacing layering uses (mm): the spread drop's allowance at a round tool's
# vertical rim would want columns 0.03 mm apart for a 6 mm ball at 1 mm (450,000 on a 20 mm
# square, 24 s of drops), where 0.1 mm gives passes of the same length in a tenth of the time.
_FINEST_SPACING = 0.1


def max_depth_of(params: dict[str, Any], tool, where: str) -> float:
    """params["max_depth_of_cut"] in mm (None or missing: the tool's diameter); positive."""
    value = params.get("max_depth_of_cut")
    if value is None:
        return float(tool.diameter)
    return number(where, "max_depth_of_cut", value, positive=True)


def _refine(stock, cutter, pieces, max_depth, tolerance, threads, cancel):
    """Insert midpoints where a straight move would cut deeper than max_depth + tolerance.

    pieces: [(xy (N, 2), zf (N,), z (N,))]; one engine call per round for all of them."""
    shortest = min(0.05, tolerance)
    todo = list(range(len(pieces)))
    for _ in range(8):
        cands, mids = [], []
        for k in todo:
            xy, zf, z = pieces[k]
            c = np.flatnonzero(np.linalg.norm(np.diff(xy, axis=0), axis=1) > 2 * shortest)
            cands.append(c)
            mids.append(0.5 * (xy[c] + xy[c + 1]))
        if not todo or sum(len(c) for c in cands) == 0:
            break
        h_all = stock.drop(cutter, np.concatenate(mids), spread=True, threads=threads, cancel=cancel)
        offset, again = 0, []
        for k, c, mid in zip(todo, cands, mids):
            h_mid = h_all[offset:offset + len(c)]
            offset += len(c)
            xy, zf, z = pieces[k]
            bad = h_mid - 0.5 * (z[c] + z[c + 1]) > max_depth + tolerance
            if not bad.any():
                continue
            ins = c[bad]
            zf_mid = 0.5 * (zf[ins] + zf[ins + 1])
            z_mid = np.maximum(zf_mid, h_mid[bad] - max_depth)
            pieces[k] = (np.insert(xy, ins + 1, mid[bad], axis=0), np.insert(zf, ins + 1, zf_mid),
                         np.insert(z, ins + 1, z_mid))
            again.append(k)
        todo = again
    return pieces


def _limit_plunges(stock, cutter, pieces, threads, cancel):
    """No steep dive into material: a move going down more steeply than _PLUNGE_ANGLE and ending
    more than _PLUNGE_DEPTH under the material there (the plain drop) has its end raised to the
    lower of those two limits: a ramp at the angle from the point before, or that depth under the
    material (after this layer is cut the material there is no higher than the point, so the next
    layer gets at least _PLUNGE_DEPTH deeper). Raised points can make the next move a dive: each
    piece is walked from its first dive on."""
    if not pieces:
        return pieces
    h_all = stock.drop(cutter, np.concatenate([xy for xy, _, _ in pieces]), threads=threads, cancel=cancel)
    slope = math.tan(math.radians(_PLUNGE_ANGLE))
    out, offset = [], 0
    for xy, zf, z in pieces:
        lowest = h_all[offset:offset + len(xy)] - _PLUNGE_DEPTH
        offset += len(xy)
        drop = slope * np.linalg.norm(np.diff(xy, axis=0), axis=1)
        dives = np.flatnonzero((z[:-1] - z[1:] > drop) & (z[1:] < lowest[1:]))
        if len(dives):
            z = z.copy()
            for i in range(int(dives[0]) + 1, len(z)):
                ramp = z[i - 1] - drop[i - 1]
                if z[i] < ramp and z[i] < lowest[i]:
                    z[i] = min(ramp, lowest[i])
        out.append((xy, zf, z))
    return out


def _links_ok(stock, cutter, pairs, limits, threads):
    """For each (a, b) tip pair: does the straight feed a -> b cut no deeper than its limit?"""
    if not pairs:
        return []
    step = stock_spacing(stock)
    segs = []
    for a, b in pairs:
        n = max(2, int(math.ceil(float(np.linalg.norm(b[:2] - a[:2])) / step)) + 1)
        t = np.linspace(0.0, 1.0, n)
        segs.append(a[None, :] + (b - a)[None, :] * t[:, None])
    h_all = stock.drop(cutter, np.concatenate(segs)[:, :2], spread=True, threads=threads)
    out, offset = [], 0
    for seg, limit in zip(segs, limits):
        h = h_all[offset:offset + len(seg)]
        offset += len(seg)
        out.append(bool(np.all(h - seg[:, 2] <= limit)))
    return out


def _set_entry_tops(stock, cutter, passes: list[Pass], threads) -> None:
    """Pass.entry_top of each pass not linked to the one before: the spread drop onto the stock
    as its layer begins (material only goes, so it bounds what any pass of the layer meets)."""
    heads = [p for p in passes if not p.linked]
    if heads:
        tops = stock.drop(cutter, np.array([p.points[0, :2] for p in heads]), spread=True, threads=threads)
        bottom = float(stock.min_corner[2])
        for p, top in zip(heads, tops):
            p.entry_top = max(float(top), bottom)


def layer_resolution(tool, max_depth: float) -> float:
    """Column spacing for layering with `tool` at `max_depth`: cam.rest_stock.resolution_for(tool),
    or finer where the tool's profile rises more than max_depth / 2 over the diagonal of a spacing
    at its rim (the spread drop's allowance), but never finer than _FINEST_SPACING (or the tool's
    own resolution, if finer). See the module docstring for what the allowance costs beyond that."""
    cutter = engine_cutter(tool)
    R = cutter.radius

    def rise(dx: float) -> float:
        return cutter.profile_height(R) - cutter.profile_height(max(0.0, R - math.sqrt(2.0) * dx))

    dx = resolution_for(tool)
    if rise(dx) <= 0.5 * max_depth:
        return dx
    finest = min(dx, _FINEST_SPACING)
    if rise(finest) > 0.5 * max_depth:
        return finest
    lo, hi = finest, dx
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if rise(mid) <= 0.5 * max_depth else (lo, mid)
    return lo


def stock_spacing(stock: ig.HeightMap) -> float:
    x, y = stock.x, stock.y
    return float(min(x[1] - x[0], y[1] - y[0]))


def model_floor(model: Any) -> float | None:
    """The lowest point of the model (an intaglio_native.Surface, (vertices, triangles) or the
    vertices; mm), under which a finish has nothing to shape; None without one."""
    if isinstance(model, ig.Surface):
        return float(model.bounds[0][2]) if model.triangle_count else None
    v = np.asarray(model[0] if isinstance(model, tuple) else model, dtype=np.float64).reshape(-1, 3)
    return float(v[:, 2].min()) if len(v) else None


def _check_layer_count(h_all: np.ndarray, finish, max_depth: float) -> None:
    """Refuse, with the numbers, a finish that would take more than _MAX_LAYERS layers."""
    deepest = float(np.max(h_all - np.concatenate([pts[:, 2] for pts, _, _, _ in finish])))
    within_budget("layers", deepest / max_depth, _MAX_LAYERS, "layers",
                  f"the stock is up to {deepest:.4g} mm above the passes and the max depth of cut is "
                  f"{max_depth:g} mm: raise the max depth of cut")


def _layer_pieces(finish, h_all: np.ndarray, layer: int, max_depth: float, eps: float):
    """The pieces layer `layer` cuts: of each finish pass (points, linked, held, z of the layer
    before), the runs still held above the finish with material over it (every held point in
    layer 1), one point more each side, each at max(finish, h - max_depth) and at least
    max_depth / 2 under the layer before. Returns [(xy, zf, z)] and, per piece, whether it
    starts where its finish pass was linked."""
    pieces, starts = [], []
    offset = 0
    for pts, linked, held, z_prev in finish:
        h = h_all[offset:offset + len(pts)]
        offset += len(pts)
        zf = pts[:, 2]
        keep = held if layer == 1 else held & (h > zf + eps)
        target = h - max_depth
        if z_prev is not None:
            # at least max_depth / 2 deeper than the layer before: the spread drop may
            # hold a point on columns only other passes reach (beyond its own rim)
            target = np.minimum(target, z_prev - 0.5 * max_depth)
        if not keep.any():
            continue
        grown = keep.copy()
        grown[1:] |= keep[:-1]
        grown[:-1] |= keep[1:]
        edges = np.flatnonzero(np.diff(np.concatenate([[0], grown.astype(np.int8), [0]])))
        for a, b in zip(edges[::2], edges[1::2]):
            pieces.append((pts[a:b, :2], zf[a:b], np.maximum(zf[a:b], target[a:b])))
            starts.append(bool(linked and a == 0))
    return pieces, starts


def _layer_links(stock, cutter, pieces, starts, max_depth: float, tolerance: float, reach: float,
                 threads) -> set[int]:
    """Which pieces are linked to the one before: the finish's own links where the straight feed
    cuts no deeper than a pass may; a new one (to a piece within `reach`) only through cleared
    stock (tolerance / 2), so it cannot touch the model under the stock."""
    pairs, limits, which = [], [], []
    for k in range(1, len(pieces)):
        a = np.append(pieces[k - 1][0][-1], pieces[k - 1][2][-1])
        b = np.append(pieces[k][0][0], pieces[k][2][0])
        if starts[k]:
            pairs.append((a, b)), limits.append(max_depth + tolerance), which.append(k)
        elif float(np.linalg.norm(b[:2] - a[:2])) <= reach:
            pairs.append((a, b)), limits.append(0.5 * tolerance), which.append(k)
    return {k for k, ok in zip(which, _links_ok(stock, cutter, pairs, limits, threads)) if ok}


def layer_toolpath(toolpath: Toolpath, stock: ig.HeightMap, max_depth: float, *, tolerance: float = 0.01,
                   floor: float | None = None, threads: int = 0, progress: Callable[[float], Any] | None = None,
                   cancel: Any = None) -> Toolpath:
    """`toolpath` cut in layers into `stock` (cut here) at most max_depth deep; see the module
    docstring. Nothing is cut below `floor` (the model's lowest point) or the stock's bottom."""
    max_depth = number("layers", "max_depth_of_cut", max_depth, positive=True)
    tolerance = number("layers", "tolerance", tolerance, positive=True)
    cutter = engine_cutter(toolpath.tool)
    # nothing below `floor` (the model's lowest point) nor the stock's bottom is cut: a tool
    # hanging over the model's edge would go on down beside it, a tapered one 15 mm and more,
    # into the slab around a relief and the machine's bed; raising a point never gouges
    bottom = max(float(stock.min_corner[2]), -math.inf if floor is None else float(floor))
    finish = [(np.column_stack([p.points[:, :2], np.maximum(p.points[:, 2], bottom)]), p.linked,
               np.ones(len(p.points), bool), None) for p in toolpath.passes]
    eps = 0.5 * tolerance
    out: list[Pass] = []
    layer = 0
    while finish:
        layer += 1
        if layer > _MAX_LAYERS:
            raise ValueError(f"layers: more than {_MAX_LAYERS} layers of {max_depth:g} mm; raise max_depth_of_cut")
        checkpoint(progress, cancel, min(0.95, 1.0 - 1.0 / (layer + 1)), "the layered finish")
        xy_all = np.concatenate([pts[:, :2] for pts, _, _, _ in finish])
        h_all = stock.drop(cutter, xy_all, spread=True, threads=threads, cancel=cancel)
        if layer == 1:
            _check_layer_count(h_all, finish, max_depth)
        pieces, starts = _layer_pieces(finish, h_all, layer, max_depth, eps)
        pieces = _refine(stock, cutter, pieces, max_depth, tolerance, threads, cancel)
        pieces = _limit_plunges(stock, cutter, pieces, threads, cancel)
        linked_at = _layer_links(stock, cutter, pieces, starts, max_depth, tolerance, 2 * toolpath.tool.diameter,
                                 threads)
        level: list[Pass] = []
        remaining = []
        for k, (xy, zf, z) in enumerate(pieces):
            level.append(Pass(points=np.column_stack([xy, z]), linked=k in linked_at))
            above = z > zf + 1e-9
            if above.any():
                remaining.append((np.column_stack([xy, zf]), False, above, z))
        if not level:
            break
        _set_entry_tops(stock, cutter, level, threads)
        stock.cut(cutter, cutting_paths(Toolpath(name="", tool=toolpath.tool, passes=level)), threads=threads,
                  cancel=cancel)
        out.extend(level)
        # the next layer revisits every piece that was held above its finish anywhere
        finish = remaining
    result = Toolpath(name=toolpath.name, tool=toolpath.tool, passes=out, safe_z=toolpath.safe_z, kind=toolpath.kind,
                      empty_reason=toolpath.empty_reason)
    if out:
        result.safe_z = max(toolpath.safe_z, max(float(p.points[:, 2].max()) for p in out) + 1.0)
    elif toolpath.passes:
        result.empty_reason = "the operations above already cut the stock down to all of its passes"
    return result


def checked_inputs(inputs: Any, tool, params: dict[str, Any], where: str) -> Any:
    """inputs with a stock box, after the shared checks (cam.rest_stock.check_stock) and the
    max depth of cut's; the strategies' adapters call it first so bad input fails before any work.
    Without a stock box (a bare OperationInputs) the stock is the model's bounds grown by the
    tool's radius in XY."""
    lo = np.asarray(inputs.stock_min, dtype=np.float64)
    hi = np.asarray(inputs.stock_max, dtype=np.float64)
    if not (hi > lo).any() and len(inputs.vertices):
        v = np.asarray(inputs.vertices, dtype=np.float64)
        r = tool.radius
        inputs = type(inputs)(**{**vars(inputs), "stock_min": v.min(axis=0) - [r, r, 0.0],
                                 "stock_max": v.max(axis=0) + [r, r, 0.0]})
    check_stock(inputs, tool, number(where, "stock_to_leave", params.get("stock_to_leave", 0.0)), where)
    max_depth_of(params, tool, where)
    return inputs


def depth_safe(toolpath: Toolpath, inputs: Any, params: dict[str, Any], where: str, threads: int = 0,
               progress: Callable[[float], Any] | None = None, cancel: Any = None) -> Toolpath:
    max_depth = max_depth_of(params, toolpath.tool, where)
    inputs = checked_inputs(inputs, toolpath.tool, params, where)
    lo, hi = np.asarray(inputs.stock_min, dtype=np.float64), np.asarray(inputs.stock_max, dtype=np.float64)
    stock = rest_stock(lo, hi, getattr(inputs, "previous_toolpaths", []) or [],
                       layer_resolution(toolpath.tool, max_depth), threads=threads, cancel=cancel)
    return layer_toolpath(toolpath, stock, max_depth, tolerance=float(params.get("tolerance", 0.01)),
                          floor=model_floor(inputs.vertices), threads=threads, progress=progress, cancel=cancel)
