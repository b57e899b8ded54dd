"""Outline regions for the 2D operations (bpy-free).

The 2D operations (profile, pocket, V-carve) work on the even-odd region of
closed XY loops: a loop inside an even number of others bounds material, one
inside an odd number bounds a hole. `region()` hands the raw loops to the
engine, which cleans them (repeated points, zero-length segments, spikes,
collinear points), rejects crossings and touches with a ValueError naming the
loop and the point, orients them (material on the left: outer loops
counter-clockwise, holes clockwise) and builds their Voronoi diagram once, for
every offset and V-carve query that follows.

Also here: the shared Z bookkeeping. Outlines lie at the stock top (or at
z = 0 when the stock is not given); cut depths are measured down from the
stock top `stock_max[2]`.
"""
from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np


def engine():
    import intaglio_native

    return intaglio_native


def as_loops(loops: Sequence[Any]) -> list[np.ndarray]:
    """The loops as (K, 2) float64 arrays (a trailing Z column is dropped)."""
    out = []
    for i, loop in enumerate(loops):
        a = np.asarray(loop, dtype=np.float64)
        if a.ndim != 2 or a.shape[1] not in (2, 3):
            raise ValueError(f"outline loop {i} must have shape (K, 2), got {a.shape}")
        out.append(np.ascontiguousarray(a[:, :2]))
    if not out:
        raise ValueError("no closed outlines were given")
    return out


def region(loops: Sequence[Any], progress=None, cancel=None):
    """An intaglio_native.OutlineRegion of the loops (cleaned, nested, with its diagram)."""
    return engine().OutlineRegion(as_loops(loops), progress=progress, cancel=cancel)


def top_z(inputs) -> float:
    """Height of the outlines' plane: the stock top."""
    smin = np.asarray(inputs.stock_min, dtype=np.float64)
    smax = np.asarray(inputs.stock_max, dtype=np.float64)
    if smax.shape != (3,) or not np.isfinite(smax).all():
        raise ValueError("the stock's top corner must be three finite numbers")
    if smin.shape == (3,) and np.all(smin == 0) and np.all(smax == 0):
        return 0.0
    return float(smax[2])


def number(params: dict, key: str, default: float, *, positive: bool = False, minimum: float | None = None) -> float:
    """params[key] as a finite float, ValueError naming the key when it is not acceptable."""
    value = params.get(key, default)
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"parameter '{key}' must be a number, got {value!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"parameter '{key}' must be finite, got {value}")
    if positive and not value > 0:
        raise ValueError(f"parameter '{key}' must be positive, got {value:g}")
    if minimum is not None and value < minimum:
        raise ValueError(f"parameter '{key}' must be at least {minimum:g}, got {value:g}")
    return value


def depth_levels(top: float, depth: float, stepdown: float | None) -> list[float]:
    """Z of each cutting level from the top down to top - depth (one level when stepdown is 0/None)."""
    if not depth > 0:
        raise ValueError(f"cut depth must be positive, got {depth:g} mm")
    if not stepdown or stepdown <= 0 or stepdown >= depth:
        return [top - depth]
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


def point_in_loop(loop: np.ndarray, point) -> bool:
    """Even-odd test of one point against a closed (K, 2) loop."""
    x, y = float(point[0]), float(point[1])
    a = loop
    b = np.roll(loop, -1, axis=0)
    crosses = (a[:, 1] > y) != (b[:, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xs = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return bool(np.count_nonzero(crosses & (x < xs)) % 2)
