"""Results back into the scene: toolpath curve objects and stock meshes.

Toolpaths live in the "Toolpaths" collection, one curve object per
operation, tagged with the operation's name and replaced on recompute. Each
may have a child curve object with its rapids and retracts (write_rapids) in
the "Rapids" collection inside "Toolpaths" (so that nothing reads it as a
toolpath, and one checkbox hides them all), removed and renamed with its
toolpath.
Points are written with foreach_set (no per-point Python loops).
"""
from __future__ import annotations

import math

import bpy
import numpy as np

from .units import mm_per_blender_unit

TOOLPATH_COLLECTION = "Toolpaths"
RAPIDS_COLLECTION = "Rapids"  # inside TOOLPATH_COLLECTION
SIMULATION_COLLECTION = "Simulation"
TAG = "intaglio_operation"  # custom property naming the operation an object shows
LINKED = "intaglio_linked"  # per-spline flags: 1 = reached at feed from the previous spline's end
ENTRY_TOP = "intaglio_entry_top"  # per-spline Pass.entry_top (mm, NaN: unknown)
ENTRY_START = "intaglio_entry_start"  # per-spline start point (mm, world) the entry top was found for
MADE_FROM = "intaglio_made_from"  # {part: digest} of what the toolpath was computed from (operators/provenance.py)
DIGEST = "intaglio_digest"  # the digest of all of it, which the operations below it start from
ESTIMATE = "intaglio_estimate"  # cam.estimate.Motion.as_dict() of the toolpath exported alone
RAPIDS_OF = "intaglio_rapids_of"  # on a rapids object: the toolpath (its TAG) whose rapids it shows
RAPIDS_MATERIAL = "Intaglio rapids"
RAPID_COLOUR = (1.0, 0.3, 0.05, 1.0)  # orange-red: apart from the black wires of the cuts
RAPID_THICKNESS = 0.15  # mm: the rapids are thin tubes, so Solid mode shows their material's colour


def _collection(scene, name: str):
    coll = bpy.data.collections.get(name)
    if coll is None:
        coll = bpy.data.collections.new(name)
    if coll.name not in scene.collection.children:
        scene.collection.children.link(coll)
    return coll


def _remove_tagged(coll, tag_value: str) -> None:
    for obj in list(coll.objects):
        if obj.get(TAG) == tag_value:
            data = obj.data
            bpy.data.objects.remove(obj, do_unlink=True)
            if data is not None and data.users == 0:
                if isinstance(data, bpy.types.Curve):
                    bpy.data.curves.remove(data)
                elif isinstance(data, bpy.types.Mesh):
                    bpy.data.meshes.remove(data)


def remove_toolpath(scene, operation_name: str) -> None:
    coll = bpy.data.collections.get(TOOLPATH_COLLECTION)
    if coll is not None:
        _remove_tagged(coll, operation_name)
    _remove_rapids(operation_name)


def _remove_rapids(operation_name: str) -> None:
    coll = bpy.data.collections.get(RAPIDS_COLLECTION)
    for obj in list(coll.objects) if coll is not None else []:
        if obj.get(RAPIDS_OF) == operation_name:
            data = obj.data
            bpy.data.objects.remove(obj, do_unlink=True)
            if data is not None and data.users == 0:
                bpy.data.curves.remove(data)


def find_toolpath_object(scene, operation_name: str):
    coll = bpy.data.collections.get(TOOLPATH_COLLECTION)
    if coll is None:
        return None
    for obj in coll.objects:
        if obj.get(TAG) == operation_name:
            return obj
    return None


def rename_toolpath(scene, old_name: str, new_name: str) -> None:
    """The toolpath object of operation `old_name` (if any) becomes operation `new_name`'s."""
    obj = find_toolpath_object(scene, old_name)
    if obj is not None:
        obj[TAG] = new_name
        obj.name = f"{new_name} toolpath"
        if obj.data is not None:
            obj.data.name = f"{new_name} toolpath"
    rapids = find_rapids_object(scene, old_name)
    if rapids is not None:
        rapids[RAPIDS_OF] = new_name
        rapids.name = rapids.data.name = f"{new_name} rapids"


def write_toolpath(scene, operation_name: str, passes: list[np.ndarray], linked: list[bool] | None = None,
                   entry_tops: list[float | None] | None = None, made_from: dict | None = None,
                   digest: str | None = None):
    """One curve object with a POLY spline per pass; points in mm -> scene units.

    Replaces the object an earlier compute of the same operation made. The
    passes' `linked` flags and entry tops (cam.toolpath.Pass.entry_top) are kept
    on the object so the G-code export can rebuild the Toolpath from what the
    user sees (edits included: an entry top is dropped once its spline's start
    moves, see read_toolpath_passes), and so are the digests of what it was
    computed from (made_from, digest: operators/provenance.py).
    """
    scale = 1.0 / mm_per_blender_unit(scene)
    coll = _collection(scene, TOOLPATH_COLLECTION)
    _remove_tagged(coll, operation_name)
    _remove_rapids(operation_name)  # drawn again from the new toolpath (operators/estimates.py)
    curve = bpy.data.curves.new(f"{operation_name} toolpath", "CURVE")
    curve.dimensions = "3D"
    for pts in passes:
        pts = np.asarray(pts, dtype=np.float64)
        spline = curve.splines.new("POLY")
        spline.points.add(len(pts) - 1)
        co = np.ones((len(pts), 4), dtype=np.float64)
        co[:, :3] = pts * scale
        spline.points.foreach_set("co", co.ravel())
    obj = bpy.data.objects.new(f"{operation_name} toolpath", curve)
    obj[TAG] = operation_name
    obj[LINKED] = [int(bool(x)) for x in (linked if linked is not None else [False] * len(passes))]
    if entry_tops is not None and any(t is not None for t in entry_tops):
        obj[ENTRY_TOP] = [math.nan if t is None else float(t) for t in entry_tops]
        obj[ENTRY_START] = [float(v) for pts in passes for v in np.asarray(pts, dtype=np.float64)[0]]
    if made_from is not None:
        obj[MADE_FROM] = {k: str(v) for k, v in made_from.items()}
        obj[DIGEST] = str(digest or "")
    coll.objects.link(obj)
    return obj


def _rapids_material():
    mat = bpy.data.materials.get(RAPIDS_MATERIAL)
    if mat is None:
        mat = bpy.data.materials.new(RAPIDS_MATERIAL)
        mat.diffuse_color = RAPID_COLOUR  # what Solid mode shows (its default colour is the material's)
        tree = mat.node_tree
        bsdf = next((n for n in tree.nodes if n.type == "BSDF_PRINCIPLED"), None) if tree is not None else None
        if bsdf is not None:  # Material Preview
            bsdf.inputs["Base Color"].default_value = RAPID_COLOUR
    return mat


def write_rapids(scene, owner, polylines: list[np.ndarray]):
    """The rapid and retract moves of toolpath object `owner` ((K, 3) world-mm polylines, as the
    G-code writer emits them: cam.estimate.ToolpathPart.rapids) as its child curve object, thin
    tubes in RAPID_COLOUR (material and object colour), hidden from renders. Replaces the
    owner's earlier rapids; with no polylines there are none. Returns the object or None."""
    tag = owner[TAG]
    _remove_rapids(tag)
    lines = [np.asarray(p, dtype=np.float64) for p in polylines if len(p) >= 2]
    if not lines:
        return None
    scale = 1.0 / mm_per_blender_unit(scene)
    curve = bpy.data.curves.new(f"{tag} rapids", "CURVE")
    curve.dimensions = "3D"
    curve.bevel_depth = RAPID_THICKNESS * scale
    curve.bevel_resolution = 0
    for pts in lines:
        spline = curve.splines.new("POLY")
        spline.points.add(len(pts) - 1)
        co = np.ones((len(pts), 4), dtype=np.float64)
        co[:, :3] = pts * scale
        spline.points.foreach_set("co", co.ravel())
    curve.materials.append(_rapids_material())
    obj = bpy.data.objects.new(f"{tag} rapids", curve)
    obj[RAPIDS_OF] = tag
    obj.color = RAPID_COLOUR  # for the Object colour shading too
    obj.hide_render = True
    _rapids_collection(scene).objects.link(obj)
    obj.parent = owner  # moves with its toolpath; the points stay where written
    obj.matrix_parent_inverse = owner.matrix_world.inverted()
    return obj


def _rapids_collection(scene):
    parent = _collection(scene, TOOLPATH_COLLECTION)
    coll = bpy.data.collections.get(RAPIDS_COLLECTION)
    if coll is None:
        coll = bpy.data.collections.new(RAPIDS_COLLECTION)
    if coll.name not in parent.children:
        parent.children.link(coll)
    return coll


def find_rapids_object(scene, operation_name: str):
    coll = bpy.data.collections.get(RAPIDS_COLLECTION)
    for obj in coll.objects if coll is not None else []:
        if obj.get(RAPIDS_OF) == operation_name:
            return obj
    return None


def read_toolpath_passes(scene, obj) -> list[tuple[np.ndarray, bool, float | None]]:
    """(points (N, 3) mm, linked, entry top mm or None) for each spline of a toolpath curve
    object, in world space. An entry top is kept only while its spline starts where it did
    when computed (within 1e-6 mm): a moved object or an edited start drops it."""
    scale = mm_per_blender_unit(scene)
    m = np.array(obj.matrix_world, dtype=np.float64)
    flags = list(obj.get(LINKED, []))
    tops = list(obj.get(ENTRY_TOP, []))
    starts = np.array(list(obj.get(ENTRY_START, [])), dtype=np.float64).reshape(-1, 3)
    passes = []
    for i, spline in enumerate(obj.data.splines):
        if spline.type == "POLY":
            co = np.empty(len(spline.points) * 4)
            spline.points.foreach_get("co", co)
            pts = co.reshape(-1, 4)[:, :3]
        else:  # a user converted it: take the control points
            co = np.empty(len(spline.bezier_points) * 3)
            spline.bezier_points.foreach_get("co", co)
            pts = co.reshape(-1, 3)
        pts = (pts @ m[:3, :3].T + m[:3, 3]) * scale
        top = tops[i] if i < len(tops) and i < len(starts) and len(pts) else math.nan
        if not (math.isfinite(top) and np.abs(pts[0] - starts[i]).max() <= 1e-6):
            top = None
        passes.append((pts, bool(flags[i]) if i < len(flags) else False, top))
    return passes


def write_mesh(scene, name: str, vertices_mm: np.ndarray, triangles: np.ndarray,
               point_colors: np.ndarray | None = None, collection: str = SIMULATION_COLLECTION):
    """A mesh object from (V, 3) mm vertices and (T, 3) triangles, replacing one of the same name."""
    scale = 1.0 / mm_per_blender_unit(scene)
    coll = _collection(scene, collection)
    _remove_tagged(coll, name)
    verts = np.ascontiguousarray(vertices_mm, dtype=np.float64) * scale
    tris = np.ascontiguousarray(triangles, dtype=np.int32)
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(verts))
    mesh.vertices.foreach_set("co", verts.astype(np.float32).ravel())
    mesh.loops.add(3 * len(tris))
    mesh.loops.foreach_set("vertex_index", tris.ravel())
    mesh.polygons.add(len(tris))
    mesh.polygons.foreach_set("loop_start", np.arange(0, 3 * len(tris), 3, dtype=np.int32))
    mesh.update(calc_edges=True)
    mesh.validate(verbose=False)
    if point_colors is not None:
        attr = mesh.color_attributes.new("deviation", "FLOAT_COLOR", "POINT")
        rgba = np.ones((len(verts), 4), dtype=np.float32)
        rgba[:, :3] = np.asarray(point_colors, dtype=np.float32)[:, :3]
        attr.data.foreach_set("color", rgba.ravel())
    obj = bpy.data.objects.new(name, mesh)
    obj[TAG] = name
    coll.objects.link(obj)
    return obj


DEVIATION_MATERIAL = "Intaglio deviation"


def show_point_colours(scene, obj, attribute: str) -> None:
    """Make `attribute` (a colour attribute of obj's mesh) what the user sees: the active colour,
    a material whose base colour reads it (Material Preview, Rendered, Cycles, EEVEE), and the
    Solid shading of every 3D viewport and of Workbench renders set to show attributes."""
    obj.data.color_attributes.active_color_name = attribute
    mat = bpy.data.materials.get(DEVIATION_MATERIAL) or bpy.data.materials.new(DEVIATION_MATERIAL)
    if bpy.app.version < (5, 0, 0):  # 5.0 materials always use nodes (use_nodes is deprecated there)
        mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    bsdf = next((n for n in nodes if n.type == "BSDF_PRINCIPLED"), None) or nodes.new("ShaderNodeBsdfPrincipled")
    node = next((n for n in nodes if n.type == "ATTRIBUTE"), None) or nodes.new("ShaderNodeAttribute")
    node.attribute_name = attribute
    links.new(node.outputs["Color"], bsdf.inputs["Base Color"])
    obj.data.materials.clear()
    obj.data.materials.append(mat)
    scene.display.shading.color_type = "VERTEX"  # Workbench renders: "Attribute"
    for screen in bpy.data.screens:
        for area in screen.areas:
            for space in area.spaces:
                if space.type == "VIEW_3D":
                    space.shading.color_type = "VERTEX"

