"""The stock as the earlier operations of a job leave it: one home.

Entry points
------------
cutting_paths(toolpath) -> list[(K, 3) arrays]
    The polylines the tool's tip follows while cutting: each pass, a linked
    pass starting from the previous pass's end (the feed move that joins
    them). Rapids, retracts and plunges down to a pass's first point cut
    nothing beyond what the pass's first point cuts (the tool only comes down
    from above the stock there).

rest_stock(stock_min, stock_max, previous, resolution, threads=0, progress=None, cancel=None)
    -> intaglio_native.HeightMap
    The job's stock box (mm) as a height map of column tops at most
    `resolution` apart, cut by every toolpath of `previous` in order (each
    with its own tool's cutter). With no previous toolpaths it is the box.

resolution_for(tool) -> float
    The default column spacing for an operation with `tool`: a tenth of its
    diameter, between 0.05 and 0.5 mm (fine enough to see the scallops a
    tool leaves between passes a few tenths of a millimetre apart).

check_stock(inputs, tool, stock_to_leave, where)
    The bad-input checks every depth-aware strategy shares: a stock box with
    extent, a tool no wider than the stock, a stock thicker than the stock
    to leave. Raises ValueError naming the operation.

Limits: the height map's (intaglio_native.HeightMap): the material between
columns and undercuts are not represented; arcs of G2/G3 fitting are replayed
as the polylines they were fitted to.
"""
from __future__ import annotations

from typing import Any, Callable, Sequence

import numpy as np

import intaglio_native as ig

from .cutters import engine_cutter
from .params import number
from .toolpath import Toolpath
from .tools import Tool


def cutting_paths(toolpath: Toolpath) -> list[np.ndarray]:
    paths: list[np.ndarray] = []
    here = None
    for p in toolpath.passes:
        pts = p.points
        if p.linked and here is not None:
            pts = np.vstack([here[None, :], pts])
        paths.append(pts)
        here = p.points[-1]
    return paths


def resolution_for(tool: Tool) -> float:
    return float(min(0.5, max(0.05, tool.diameter / 10.0)))


def rest_stock(stock_min: Sequence[float], stock_max: Sequence[float], previous: Sequence[Toolpath],
               resolution: float, threads: int = 0, progress: Callable[[float], Any] | None = None,
               cancel: Any = None) -> ig.HeightMap:
    lo = np.asarray(stock_min, dtype=np.float64)
    hi = np.asarray(stock_max, dtype=np.float64)
    resolution = number("rest stock", "resolution", resolution, positive=True)
    hm = ig.HeightMap(lo, hi, resolution)
    todo = [tp for tp in previous if tp is not None and not tp.is_empty()]
    for i, tp in enumerate(todo):
        stage = None if progress is None else (lambda f, i=i: progress((i + f) / len(todo)))
        hm.cut(engine_cutter(tp.tool), cutting_paths(tp), threads=threads, progress=stage, cancel=cancel)
    return hm


def check_stock(inputs: Any, tool: Tool, stock_to_leave: float, where: str) -> tuple[np.ndarray, np.ndarray]:
    """(stock_min, stock_max) after the shared checks; ValueError naming the problem."""
    lo = np.asarray(inputs.stock_min, dtype=np.float64)
    hi = np.asarray(inputs.stock_max, dtype=np.float64)
    if lo.shape != (3,) or hi.shape != (3,) or not (np.isfinite(lo).all() and np.isfinite(hi).all()):
        raise ValueError(f"{where}: the stock box must be two finite (x, y, z) corners")
    size = hi - lo
    if not (size > 0).all():
        raise ValueError(f"{where}: the stock box must have a positive size in X, Y and Z, got "
                         f"{size[0]:g} x {size[1]:g} x {size[2]:g} mm")
    if tool.diameter > min(size[0], size[1]):
        raise ValueError(f"{where}: tool '{tool.name}' ({tool.diameter:g} mm) is wider than the stock "
                         f"({size[0]:g} x {size[1]:g} mm)")
    if stock_to_leave >= size[2]:
        raise ValueError(f"{where}: the stock is {size[2]:g} mm thick, not more than the stock to leave "
                         f"({stock_to_leave:g} mm)")
    return lo, hi
