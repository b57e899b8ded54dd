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
    The adapter the RASTER, WATERLINE, STEEP_SHALLOW and REST kinds share:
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
the same rule, but only the runs where material is still above the finish
(h > z_finish + tolerance / 2; one point more at each end, so a run starts
and ends in cleared material), until no material is left above the finish.
So a finish after a roughing that left little is one layer, and layers never
visit cleared ground. A segment whose midpoint would cut deeper than
max_depth + tolerance (h is not linear between points) gets the midpoint
inserted, up to min(0.05 mm, tolerance)-short segments. A linked pass stays
linked only when the straight feed from the previous pass's end also cuts no
deeper than that (checked every resolution of the stock); pieces of later
layers are linked to the previous piece when it is within two tool diameters
and the straight feed between them stays in cleared stock (it cuts nothing, so
it cannot touch the model under the stock); otherwise the tool retracts.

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
from .params import number
from .rest_stock import check_stock, cutting_paths, resolution_for, rest_stock
from .toolpath import Pass, Toolpath

_MAX_LAYERS = 10_000


def max_depth_of(params: dict[str, Any], tool, where: str) -> float:
    """params["max_depth_of_cut"] in mm (None or missing: the tool's diameter); positive."""
    value = params.get("max_depth_of_cut")
    if value is None:
        return float(tool.diameter)
    return number(where, "max_depth_of_cut", value, positive=True)


def _layer_points(xy, zf, h, max_depth):
    return np.maximum(zf, h - max_depth)


def _refine(stock, cutter, pts, zf, z, max_depth, tolerance, threads, cancel):
    """Insert midpoints where the straight move would cut deeper than max_depth + tolerance."""
    shortest = min(0.05, tolerance)
    for _ in range(8):
        if len(pts) < 2:
            break
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        cand = np.flatnonzero(seg > 2 * shortest)
        if len(cand) == 0:
            break
        mid_xy = 0.5 * (pts[cand, :2] + pts[cand + 1, :2])
        h_mid = stock.drop(cutter, mid_xy, threads=threads, cancel=cancel)
        z_line = 0.5 * (z[cand] + z[cand + 1])
        bad = h_mid - z_line > max_depth + tolerance
        if not bad.any():
            break
        ins = cand[bad]
        zf_mid = 0.5 * (zf[ins] + zf[ins + 1])
        z_mid = np.maximum(zf_mid, h_mid[bad] - max_depth)
        pts = np.insert(pts, ins + 1, np.column_stack([mid_xy[bad], z_mid]), axis=0)
        zf = np.insert(zf, ins + 1, zf_mid)
        z = np.insert(z, ins + 1, z_mid)
    pts = pts.copy()
    pts[:, 2] = z
    return pts, zf


def _link_ok(stock, cutter, a, b, max_depth, tolerance, threads):
    n = max(2, int(math.ceil(float(np.linalg.norm(b[:2] - a[:2])) / stock_spacing(stock))) + 1)
    t = np.linspace(0.0, 1.0, n)
    seg = a[None, :] + (b - a)[None, :] * t[:, None]
    h = stock.drop(cutter, seg[:, :2], threads=threads)
    return bool(np.all(h - seg[:, 2] <= max_depth + tolerance))


def stock_spacing(stock: ig.HeightMap) -> float:
    x, y = stock.x, stock.y
    return float(min(x[1] - x[0], y[1] - y[0]))


def layer_toolpath(toolpath: Toolpath, stock: ig.HeightMap, max_depth: float, *, tolerance: float = 0.01,
                   threads: int = 0, progress: Callable[[float], Any] | None = None, cancel: Any = None) -> Toolpath:
    max_depth = number("layers", "max_depth_of_cut", max_depth, positive=True)
    tolerance = number("layers", "tolerance", tolerance, positive=True)
    cutter = engine_cutter(toolpath.tool)
    finish = [(p.points, p.linked) for p in toolpath.passes]
    eps = 0.5 * tolerance
    out: list[Pass] = []
    here = None
    layer = 0
    while finish:
        layer += 1
        if layer > _MAX_LAYERS:
            raise ValueError(f"layers: more than {_MAX_LAYERS} layers of {max_depth:g} mm; raise max_depth_of_cut")
        if progress is not None and progress(min(0.95, 1.0 - 1.0 / (layer + 1))) is False:
            raise ig.Cancelled("cancelled")
        xy_all = np.concatenate([pts[:, :2] for pts, _ in finish])
        h_all = stock.drop(cutter, xy_all, threads=threads, cancel=cancel)
        level: list[Pass] = []
        remaining: list[tuple[np.ndarray, bool]] = []
        offset = 0
        for pts, linked in finish:
            h = h_all[offset:offset + len(pts)]
            offset += len(pts)
            zf = pts[:, 2]
            keep = np.ones(len(pts), bool) if layer == 1 else (h > zf + eps)
            if not keep.any():
                continue
            # runs of points that still have material above the finish, one point more each side
            grown = keep.copy()
            grown[1:] |= keep[:-1]
            grown[:-1] |= keep[1:]
            edges = np.flatnonzero(np.diff(np.concatenate([[0], grown.astype(np.int8), [0]])))
            for a, b in zip(edges[::2], edges[1::2]):
                piece_xy = pts[a:b]
                z = _layer_points(piece_xy[:, :2], zf[a:b], h[a:b], max_depth)
                layered, zf_piece = _refine(stock, cutter, piece_xy, zf[a:b], z, max_depth, tolerance, threads, cancel)
                is_linked = False
                if here is not None and level:
                    if linked and a == 0:  # the finish's own link: it may cut, as deep as a pass may
                        is_linked = _link_ok(stock, cutter, here, layered[0], max_depth, tolerance, threads)
                    elif float(np.linalg.norm(layered[0, :2] - here[:2])) <= 2 * toolpath.tool.diameter:
                        # a new link only through cleared stock (the model is under the stock)
                        is_linked = _link_ok(stock, cutter, here, layered[0], 0.0, eps, threads)
                level.append(Pass(points=layered, linked=bool(is_linked)))
                here = layered[-1]
                if np.any(layered[:, 2] > zf_piece + 1e-9):
                    remaining.append((np.column_stack([layered[:, :2], zf_piece]), False))
        if not level:
            break
        stock.cut(cutter, cutting_paths(Toolpath(name="", tool=toolpath.tool, passes=level)), threads=threads,
                  cancel=cancel)
        out.extend(level)
        # the next layer revisits every pass that was held above its finish anywhere
        finish = [(np.column_stack([p[:, :2], p[:, 2]]), False) for p, _ in remaining]
        here = None
    result = Toolpath(name=toolpath.name, tool=toolpath.tool, passes=out, safe_z=toolpath.safe_z, kind=toolpath.kind)
    if out:
        result.safe_z = max(toolpath.safe_z, max(float(p.points[:, 2].max()) for p in out) + 1.0)
    return result


def depth_safe(toolpath: Toolpath, inputs: Any, params: dict[str, Any], where: str, threads: int = 0,
               progress: Callable[[float], Any] | None = None, cancel: Any = None) -> Toolpath:
    max_depth = max_depth_of(params, toolpath.tool, where)
    lo = np.asarray(inputs.stock_min, dtype=np.float64)
    hi = np.asarray(inputs.stock_max, dtype=np.float64)
    if not (hi > lo).any() and len(inputs.vertices):
        # no stock box given (a bare OperationInputs): the model's bounds, grown by the tool in XY
        v = np.asarray(inputs.vertices, dtype=np.float64)
        r = toolpath.tool.radius
        inputs = type(inputs)(**{**vars(inputs), "stock_min": v.min(axis=0) - [r, r, 0.0],
                                 "stock_max": v.max(axis=0) + [r, r, 0.0]})
    lo, hi = check_stock(inputs, toolpath.tool, float(params.get("stock_to_leave", 0.0)), where)
    stock = rest_stock(lo, hi, getattr(inputs, "previous_toolpaths", []) or [], resolution_for(toolpath.tool),
                       threads=threads, cancel=cancel)
    return layer_toolpath(toolpath, stock, max_depth, tolerance=float(params.get("tolerance", 0.01)),
                          threads=threads, progress=progress, cancel=cancel)
