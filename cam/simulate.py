"""Stock-removal simulation of toolpaths, two ways.

simulate_exact: polyhedral booleans with manifold3d. Each linear move of a
convex cutter sweeps the convex hull of the cutter at its two ends, so a move
is one `hull_points`; sweeps are unioned in batches and subtracted from the
stock, which is then re-simplified (as_original + simplify keeps a
face-milled floor from piling up coplanar triangles). The cutter is a convex
polyhedron: its profile sampled at `segments` angles (vertices on the true
surface, so the polyhedron lies inside the real cutter), with the shaft
reaching above the stock.

simulate_fast: the engine's narrow-band distance field (intaglio_native.Stock),
exact swept volumes, dual contouring.

Both follow the tool's real motion: the passes at feed and, between passes,
the links the Toolpath docstring describes (retract to safe_z, rapid, plunge;
or, for a `linked` pass, straight from the previous end to its start).
No bpy here.
"""
from __future__ import annotations

import math
from typing import Callable, Sequence

import numpy as np

from .progress import progress_range
from .toolpath import Toolpath
from .tools import Tool

try:  # the engine's exception, so callers catch one type for both simulators
    from intaglio_native import Cancelled  # type: ignore
except Exception:  # pragma: no cover - engine not built
    class Cancelled(RuntimeError):
        """The simulation was cancelled."""


def toolpath_motion(toolpath: Toolpath) -> np.ndarray:
    """The tip's whole path (K, 3): down from safe_z onto the first pass, the
    passes, the links between them, and the final retract to safe_z."""
    if toolpath.is_empty():
        return np.zeros((0, 3))
    safe = float(toolpath.safe_z)
    pieces = []
    prev_end = None
    for p in toolpath.passes:
        pts = p.points
        if prev_end is None:
            pieces.append(np.array([[pts[0, 0], pts[0, 1], safe]]))
        elif not p.linked:
            pieces.append(np.array([[prev_end[0], prev_end[1], safe], [pts[0, 0], pts[0, 1], safe]]))
        pieces.append(pts)
        prev_end = pts[-1]
    pieces.append(np.array([[prev_end[0], prev_end[1], safe]]))
    path = np.concatenate(pieces)
    # drop repeated points (zero-length moves add nothing)
    keep = np.ones(len(path), dtype=bool)
    keep[1:] = np.any(np.diff(path, axis=0) != 0, axis=1)
    return np.ascontiguousarray(path[keep])


def native_cutter(tool: Tool):
    """The engine cutter for a Tool (cam.cutters.engine_cutter; imported late so the
    exact simulator works without the engine)."""
    from .cutters import engine_cutter

    return engine_cutter(tool)


def cutter_points(tool: Tool, height: float, segments: int = 64) -> np.ndarray:
    """Points (relative to the tip) whose convex hull is the cutter up to `height`
    above the tip: rings of `segments` points on the profile, the shaft above."""
    tool.validate()
    if segments < 8:
        raise ValueError(f"cutter polyhedron needs at least 8 segments, got {segments}")
    R = tool.radius
    rings: list[tuple[float, float]] = []  # (radius, height)
    arc_steps = max(2, segments // 4)
    if tool.kind == "FLAT":
        rings.append((R, 0.0))
    elif tool.kind in ("BALL", "BULL"):
        r = R if tool.kind == "BALL" else tool.corner_radius
        flat = R - r
        for k in range(arc_steps + 1):
            phi = 0.5 * math.pi * k / arc_steps
            rings.append((flat + r * math.sin(phi), r - r * math.cos(phi)))
    elif tool.kind == "TAPERED":
        # the tip ball up to where the flank touches it, then the flank
        r, taper = tool.tip_radius, math.radians(tool.taper_angle)
        for k in range(arc_steps + 1):
            phi = (0.5 * math.pi - taper) * k / arc_steps
            rings.append((r * math.sin(phi), r - r * math.cos(phi)))
        flank_top = rings[-1][1] + (R - rings[-1][0]) / math.tan(taper)
        if flank_top < height:
            rings.append((R, flank_top))
        elif height > rings[-1][1]:
            rings.append((rings[-1][0] + (height - rings[-1][1]) * math.tan(taper), height))
    else:  # V
        half = math.radians(tool.angle) / 2
        cone_top = R / math.tan(half)
        rings.append((0.0, 0.0))
        if cone_top < height:
            rings.append((R, cone_top))
        else:
            rings.append((height * math.tan(half), height))
    top = max(height, rings[-1][1])
    tapering = tool.kind in ("V", "TAPERED")  # a cone cut off at `height` keeps its radius there
    rings.append((rings[-1][0] if tapering and rings[-1][1] >= height else R, top))
    a = 2 * math.pi * np.arange(segments) / segments
    ca, sa = np.cos(a), np.sin(a)
    pts = []
    for rho, z in rings:
        if rho <= 0:
            pts.append(np.array([[0.0, 0.0, z]]))
        else:
            pts.append(np.column_stack([rho * ca, rho * sa, np.full(segments, z)]))
    return np.concatenate(pts)


def _check_stock(stock_min, stock_max) -> tuple[np.ndarray, np.ndarray]:
    lo = np.asarray(stock_min, dtype=np.float64).reshape(-1)
    hi = np.asarray(stock_max, dtype=np.float64).reshape(-1)
    if lo.shape != (3,) or hi.shape != (3,):
        raise ValueError("stock_min and stock_max must be 3 numbers each (x, y, z)")
    if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
        raise ValueError("stock corners must be finite")
    for k, name in enumerate("xyz"):
        if not hi[k] > lo[k]:
            raise ValueError(f"stock max {name} ({hi[k]:g}) must be greater than its min ({lo[k]:g})")
    return lo, hi


def _is_cancelled(cancel) -> bool:
    if cancel is None:
        return False
    if callable(cancel):
        return bool(cancel())
    return bool(getattr(cancel, "cancelled", False))


def simulate_exact(stock_min, stock_max, toolpaths: Sequence[Toolpath],
                   progress: Callable[[float], object] | None = None, cancel=None,
                   segments: int = 64, batch: int = 50) -> tuple[np.ndarray, np.ndarray]:
    """Remaining stock after the toolpaths, by manifold3d booleans.

    Returns (vertices (V, 3) float64, triangles (T, 3) int32), a closed
    manifold, counter-clockwise seen from outside. progress(fraction) may
    return False to cancel; cancel may be an intaglio_native.CancelToken or a
    callable returning True to stop. Raises Cancelled when stopped.
    """
    import manifold3d as m3

    lo, hi = _check_stock(stock_min, stock_max)
    if batch < 1:
        raise ValueError(f"batch must be at least 1, got {batch}")
    stock = m3.Manifold.cube(tuple(hi - lo)).translate(tuple(lo))
    jobs = []
    for tp in toolpaths:
        path = toolpath_motion(tp)
        if len(path) == 0:
            continue
        height = max(hi[2] - path[:, 2].min(), 0.0) + 1.0
        pts = cutter_points(tp.tool, height, segments)
        R = tp.tool.radius
        if len(path) == 1:
            path = np.vstack([path, path])
        a, b = path[:-1], path[1:]
        # a move touches the stock only if its footprint overlaps it and the tip is below the top
        touch = ((np.minimum(a[:, 2], b[:, 2]) < hi[2])
                 & (np.maximum(a[:, 0], b[:, 0]) + R > lo[0]) & (np.minimum(a[:, 0], b[:, 0]) - R < hi[0])
                 & (np.maximum(a[:, 1], b[:, 1]) + R > lo[1]) & (np.minimum(a[:, 1], b[:, 1]) - R < hi[1]))
        jobs.append((pts, a[touch], b[touch]))
    total = sum(len(j[1]) for j in jobs)
    done = 0
    for pts, a, b in jobs:
        for s in range(0, len(a), batch):
            if _is_cancelled(cancel):
                raise Cancelled("simulation cancelled")
            hulls = [m3.Manifold.hull_points(np.vstack([pts + a[k], pts + b[k]])) for k in range(s, min(len(a), s + batch))]
            cut = m3.Manifold.batch_boolean(hulls, m3.OpType.Add) if len(hulls) > 1 else hulls[0]
            stock = (stock - cut).as_original().simplify(1e-6)
            done += len(hulls)
            if progress is not None and progress(done / max(total, 1)) is False:
                raise Cancelled("simulation cancelled")
    mesh = stock.to_mesh64()
    vertices = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3].copy()
    triangles = np.asarray(mesh.tri_verts, dtype=np.int64).astype(np.int32)
    return vertices, triangles


def simulate_stock(stock_min, stock_max, toolpaths: Sequence[Toolpath], resolution: float,
                   progress: Callable[[float], object] | None = None, cancel=None, threads: int = 0):
    """The engine's Stock after cutting the toolpaths (for meshing and deviation)."""
    import intaglio_native as native

    lo, hi = _check_stock(stock_min, stock_max)
    stock = native.Stock(lo, hi, resolution)
    paths = [(native_cutter(tp.tool), toolpath_motion(tp)) for tp in toolpaths if not tp.is_empty()]
    total = sum(len(p) for _, p in paths) or 1
    done = 0
    for cutter, path in paths:
        sub = progress_range(progress, done / total, (done + len(path)) / total)
        stock.cut(cutter, path, threads=threads, progress=sub, cancel=cancel)
        done += len(path)
    return stock


def simulate_fast(stock_min, stock_max, toolpaths: Sequence[Toolpath], resolution: float, simplify: float = 0.0,
                  progress: Callable[[float], object] | None = None, cancel=None,
                  threads: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Remaining stock by the engine's distance field: (vertices (V,3) float64, triangles (T,3) int32)."""
    stock = simulate_stock(stock_min, stock_max, toolpaths, resolution, progress=progress_range(progress, 0.0, 0.9),
                           cancel=cancel, threads=threads)
    return stock.mesh(simplify=simplify, threads=threads, cancel=cancel, progress=progress_range(progress, 0.9, 1.0))


MAX_FAST_CELLS = 4e10  # the distance field's cells a simulation may span (its narrow band is far fewer)


def check_resolution(stock_min, stock_max, resolution: float) -> None:
    """ValueError when simulate_fast at `resolution` (mm) would span more than MAX_FAST_CELLS cells."""
    lo, hi = _check_stock(stock_min, stock_max)
    if not (math.isfinite(resolution) and resolution > 0):
        raise ValueError(f"the simulation resolution must be a positive length, got {resolution!r} mm")
    cells = float(np.prod(np.ceil((hi - lo) / resolution)))
    if cells > MAX_FAST_CELLS:
        raise ValueError(f"a {resolution:g} mm resolution over a {tuple(np.round(hi - lo, 1))} mm stock is "
                         f"{cells:.2g} cells: choose a coarser resolution")


def simulate_job(stock_min, stock_max, toolpaths: Sequence[Toolpath], method: str = "FAST", resolution: float = 0.1,
                 simplify: float = 0.0, model=None, progress: Callable[[float], object] | None = None, cancel=None):
    """The stock the job's toolpaths leave, as the Simulate button shows it: (vertices, triangles,
    deviation), the mesh by `method` ("FAST": simulate_fast at `resolution`, simplified within
    `simplify` mm; "EXACT": simulate_exact) and each vertex's signed distance to the model
    ((vertices, triangles) world mm; > 0 material left, < 0 a gouge), or None without a model."""
    if method == "FAST":
        check_resolution(stock_min, stock_max, resolution)
        v, t = simulate_fast(stock_min, stock_max, toolpaths, resolution, simplify=simplify,
                             progress=progress_range(progress, 0.0, 0.9), cancel=cancel)
    elif method == "EXACT":
        v, t = simulate_exact(stock_min, stock_max, toolpaths, progress=progress_range(progress, 0.0, 0.9),
                              cancel=cancel)
    else:
        raise ValueError(f"unknown simulation method {method!r} (FAST or EXACT)")
    if model is None or not len(model[1]):
        return v, t, None
    import intaglio_native as native

    return v, t, native.deviation(v, native.Surface(*model), cancel=cancel)
