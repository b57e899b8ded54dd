"""Curve and text objects -> closed XY polylines in mm, world space.

Text is read through the evaluated object's outline curves (Object.to_curve),
so the fill, extrusion and bevel settings do not matter. Bezier segments are
subdivided uniformly with a count chosen from the second-difference bound of
the cubic, so every sample chord stays within `tolerance` mm of the curve.
Curves are projected onto the world XY plane.
"""
from __future__ import annotations

import math

import numpy as np

from .units import check_extent, mm_per_blender_unit


def _matrix(obj) -> np.ndarray:
    return np.array(obj.matrix_world, dtype=np.float64)


def _cubic_samples(p0, p1, p2, p3, tolerance: float) -> np.ndarray:
    """Points of one cubic Bezier segment, p0 included, p3 excluded."""
    # |B''| <= 6 max(|p0 - 2p1 + p2|, |p1 - 2p2 + p3|); uniform steps of 1/n keep the
    # chord error below |B''|max / (8 n^2).
    d2 = max(np.linalg.norm(p0 - 2 * p1 + p2), np.linalg.norm(p1 - 2 * p2 + p3))
    n = max(1, math.ceil(math.sqrt(6.0 * d2 / (8.0 * tolerance)))) if d2 > 0 else 1
    t = np.arange(n, dtype=np.float64)[:, None] / n
    s = 1.0 - t
    return s**3 * p0 + 3 * s * s * t * p1 + 3 * s * t * t * p2 + t**3 * p3


def _clean_loop(points: np.ndarray, eps: float) -> np.ndarray:
    """Drop repeated points (and the repeated closing point)."""
    keep = [points[0]]
    for p in points[1:]:
        if np.linalg.norm(p - keep[-1]) > eps:
            keep.append(p)
    while len(keep) > 1 and np.linalg.norm(keep[-1] - keep[0]) <= eps:
        keep.pop()
    return np.array(keep, dtype=np.float64)


def _spline_loop(spline, matrix: np.ndarray, scale: float, tolerance: float, where: str) -> np.ndarray:
    if not spline.use_cyclic_u:
        raise ValueError(f"{where} is not closed: make the spline cyclic to use it as an outline")
    if spline.type == "BEZIER":
        bp = spline.bezier_points
        n = len(bp)
        co = np.empty(n * 3)
        hl = np.empty(n * 3)
        hr = np.empty(n * 3)
        bp.foreach_get("co", co)
        bp.foreach_get("handle_left", hl)
        bp.foreach_get("handle_right", hr)
        co, hl, hr = (a.reshape(n, 3) for a in (co, hl, hr))
        # Transform control points first (affine maps keep Bezier curves), then work in mm.
        tf = lambda a: (a @ matrix[:3, :3].T + matrix[:3, 3]) * scale  # noqa: E731
        co, hl, hr = tf(co), tf(hl), tf(hr)
        pieces = [_cubic_samples(co[i], hr[i], hl[(i + 1) % n], co[(i + 1) % n], tolerance) for i in range(n)]
        pts = np.concatenate(pieces)
    elif spline.type == "POLY":
        n = len(spline.points)
        co4 = np.empty(n * 4)
        spline.points.foreach_get("co", co4)
        co = co4.reshape(n, 4)[:, :3]
        pts = (co @ matrix[:3, :3].T + matrix[:3, 3]) * scale
    else:
        raise ValueError(f"{where} is a {spline.type} spline; only Bezier and Poly splines can be outlines yet "
                         "(convert it with Curve > Set Spline Type)")
    loop = _clean_loop(pts[:, :2], eps=1e-9 * max(1.0, float(np.abs(pts).max())))
    if len(loop) < 3:
        raise ValueError(f"{where} has fewer than 3 distinct points in XY")
    return loop


def outline_loops(objects, depsgraph, scene, tolerance: float = 0.01) -> list[np.ndarray]:
    """Closed loops (K, 2) float64 mm of the given curve and text objects.

    Raises ValueError naming the object (and spline) that cannot be used.
    """
    if not tolerance > 0:
        raise ValueError(f"outline tolerance must be positive, got {tolerance}")
    scale = mm_per_blender_unit(scene)
    loops: list[np.ndarray] = []
    for obj in objects:
        if obj.type not in {"CURVE", "FONT"}:
            raise ValueError(f"'{obj.name}' is a {obj.type.lower()} object, not a curve or text")
        obj_eval = obj.evaluated_get(depsgraph)
        curve = obj_eval.to_curve(depsgraph, apply_modifiers=False)
        before = len(loops)
        try:
            matrix = _matrix(obj_eval)
            for i, spline in enumerate(curve.splines):
                loops.append(_spline_loop(spline, matrix, scale, tolerance, f"spline {i} of '{obj.name}'"))
        finally:
            obj_eval.to_curve_clear()
        if len(loops) == before:
            raise ValueError(f"'{obj.name}' has no outline (empty curve or text)")
        for loop in loops[before:]:
            check_extent(loop, f"object '{obj.name}'")
    return loops
