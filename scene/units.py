"""Scene units <-> millimetres, converted once at the boundary, and the extent Intaglio works in."""
from __future__ import annotations

import numpy as np

# Coordinates beyond this (mm from the origin, world frame) are refused: no CNC machine is
# 200 m long, and past it float64 toolpath arithmetic at 1e-6 mm would lose its exactness.
MAX_COORDINATE = 1e5


def mm_per_blender_unit(scene) -> float:
    """Millimetres in one Blender unit: 1 BU is `scale_length` metres.

    Blender stores the scale as a float32 (0.001 reads back as 1.0000000475e-3, which puts a
    point at x = 1e6 mm 0.05 mm off): it is snapped to the 7 significant digits a float32
    holds, i.e. to the decimal the user typed."""
    scale = float(scene.unit_settings.scale_length)
    if not scale > 0 or not np.isfinite(scale):
        raise ValueError(f"the scene's unit scale must be a positive number, got {scale}")
    return 1000.0 * float(f"{scale:.7g}")


def check_extent(points_mm: np.ndarray, what: str) -> np.ndarray:
    """points_mm itself; ValueError naming `what` (e.g. "object 'Relief'") when a point is not
    finite or lies farther than MAX_COORDINATE from the origin on an axis."""
    pts = np.asarray(points_mm)
    if pts.size == 0:
        return points_mm
    if not np.isfinite(pts).all():
        raise ValueError(f"{what} has a point that is not a finite number")
    far = float(np.abs(pts).max())
    if far > MAX_COORDINATE:
        raise ValueError(f"{what} reaches {far:.4g} mm from the origin; Intaglio works within "
                         f"{MAX_COORDINATE:g} mm (100 m) of it: check the object's size, location and the scene's "
                         "unit scale")
    return points_mm
