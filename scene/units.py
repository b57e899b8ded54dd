"""Scene units <-> millimetres, converted once at the boundary."""
from __future__ import annotations


def mm_per_blender_unit(scene) -> float:
    """Millimetres in one Blender unit: 1 BU is `scale_length` metres."""
    scale = scene.unit_settings.scale_length
    if not scale > 0:
        raise ValueError(f"the scene's unit scale must be positive, got {scale}")
    return 1000.0 * scale
