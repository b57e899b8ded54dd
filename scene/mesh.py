"""Selected mesh objects -> one triangle soup in mm, world space.

Read through the evaluated object (modifiers applied), triangulated with
loop triangles, copied with foreach_get: no per-vertex Python work, so a
million triangles take a fraction of a second.
"""
from __future__ import annotations

import numpy as np

from .outlines import outline_bounds_mm
from .units import check_extent, mm_per_blender_unit


def _world_vertices(mesh, matrix) -> np.ndarray:
    n = len(mesh.vertices)
    co = np.empty(n * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    co = co.reshape(n, 3).astype(np.float64)
    m = np.array(matrix, dtype=np.float64)
    return co @ m[:3, :3].T + m[:3, 3]


def mesh_arrays(objects, depsgraph, scene) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (N, 3) float64 mm and triangles (M, 3) int32 of the given mesh objects.

    Raises ValueError naming the first object that is not a mesh.
    """
    scale = mm_per_blender_unit(scene)
    all_vertices: list[np.ndarray] = []
    all_triangles: list[np.ndarray] = []
    offset = 0
    for obj in objects:
        if obj.type != "MESH":
            raise ValueError(f"'{obj.name}' is a {obj.type.lower()} object, not a mesh")
        obj_eval = obj.evaluated_get(depsgraph)
        mesh = obj_eval.to_mesh()
        try:
            mesh.calc_loop_triangles()
            nt = len(mesh.loop_triangles)
            tris = np.empty(nt * 3, dtype=np.int32)
            mesh.loop_triangles.foreach_get("vertices", tris)
            verts = _world_vertices(mesh, obj_eval.matrix_world) * scale
        finally:
            obj_eval.to_mesh_clear()
        check_extent(verts, f"object '{obj.name}'")
        all_vertices.append(verts)
        all_triangles.append(tris.reshape(nt, 3) + offset)
        offset += len(verts)
    if not all_vertices:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int32)
    return np.concatenate(all_vertices), np.concatenate(all_triangles).astype(np.int32, copy=False)


def world_bounds_mm(objects, depsgraph, scene) -> tuple[np.ndarray, np.ndarray] | None:
    """(min, max) corners in mm of the evaluated objects' world bounding boxes; curves and text by
    their outlines' points (Blender makes a flat curve's box a unit tall)."""
    scale = mm_per_blender_unit(scene)
    corners = []
    for obj in objects:
        if obj.type in {"CURVE", "FONT"}:
            box = outline_bounds_mm(obj, depsgraph, scene)
            if box is not None:
                corners.append(box)
            continue
        obj_eval = obj.evaluated_get(depsgraph)
        m = np.array(obj_eval.matrix_world, dtype=np.float64)
        box = np.array([tuple(c) for c in obj_eval.bound_box], dtype=np.float64)
        if len(box):
            corners.append((box @ m[:3, :3].T + m[:3, 3]) * scale)
    if not corners:
        return None
    pts = np.concatenate(corners)
    return pts.min(axis=0), pts.max(axis=0)
