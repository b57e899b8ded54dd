"""Operators: list editing, sources, and clear errors that leave the scene unchanged."""
import bpy
import pytest


def _state(scene):
    """What an operator must not change when it fails."""
    return (sorted(o.name for o in bpy.data.objects), sorted(c.name for c in bpy.data.collections),
            sorted(c.name for c in bpy.data.curves))


def _select_only(*objects):
    bpy.ops.object.select_all(action="DESELECT")
    for o in objects:
        o.select_set(True)
    if objects:
        bpy.context.view_layer.objects.active = objects[0]


def test_tool_library_add_remove(scene, run_op):
    job = scene.intaglio
    for kind in ("FLAT", "BALL", "BULL", "V", "TAPERED"):
        assert run_op("tool_add", kind=kind)[0] == {"FINISHED"}
    assert [t.kind for t in job.tools] == ["FLAT", "BALL", "BULL", "V", "TAPERED"]
    assert len({t.name for t in job.tools}) == 5
    assert [t.number for t in job.tools] == [1, 2, 3, 4, 5]
    job.active_tool = 1
    assert run_op("tool_remove")[0] == {"FINISHED"}
    assert [t.kind for t in job.tools] == ["FLAT", "BULL", "V", "TAPERED"]


def test_tool_in_use_is_not_removed(scene, run_op):
    job = scene.intaglio
    run_op("tool_add", kind="BALL")
    run_op("operation_add", kind="RASTER")
    job.active_tool = 0
    result, message = run_op("tool_remove")
    assert result == {"ERROR"} and "is used by Raster finish" in message
    assert len(job.tools) == 1


def test_operation_add_takes_matching_selection(scene, run_op):
    bpy.ops.mesh.primitive_cube_add()
    cube = bpy.context.active_object
    bpy.ops.object.text_add()
    text = bpy.context.active_object
    _select_only(cube, text)
    run_op("tool_add", kind="BALL")
    assert run_op("operation_add", kind="RASTER")[0] == {"FINISHED"}
    assert run_op("operation_add", kind="RASTER")[0] == {"FINISHED"}
    job = scene.intaglio
    assert [s.object for s in job.operations[0].sources] == [cube]
    assert job.operations[0].tool_name == job.tools[0].name
    assert [op.name for op in job.operations] == ["Raster finish", "Raster finish 2"]
    job.active_operation = 1
    assert run_op("operation_move", direction="UP")[0] == {"FINISHED"}
    assert job.operations[0].name == "Raster finish 2" and job.active_operation == 0
    assert run_op("operation_remove")[0] == {"FINISHED"}
    assert [op.name for op in job.operations] == ["Raster finish"]


def test_sources_from_empty_selection_is_an_error(scene, run_op):
    run_op("operation_add", kind="RASTER")
    _select_only()
    before = _state(scene)
    result, message = run_op("sources_from_selection")
    assert result == {"ERROR"} and "nothing is selected" in message
    assert _state(scene) == before


def test_sources_must_match_the_kind(scene, run_op):
    run_op("operation_add", kind="RASTER")
    bpy.ops.object.text_add()
    text = bpy.context.active_object
    text.name = "Sign"
    _select_only(text)
    result, message = run_op("sources_from_selection")
    assert result == {"ERROR"} and "needs mesh objects; not usable: Sign" in message
    assert len(scene.intaglio.operations[0].sources) == 0


def test_compute_without_operations_is_greyed_out_with_a_reason(scene):
    with pytest.raises(RuntimeError, match="Add an operation first"):
        bpy.ops.intaglio.compute()
    with pytest.raises(RuntimeError, match="No enabled operations"):
        bpy.ops.intaglio.compute_all()


def _raster_job(scene, run_op, **tool):
    bpy.ops.mesh.primitive_plane_add(size=0.05)  # 50 mm at the default 1 BU = 1 m
    plane = bpy.context.active_object
    _select_only(plane)
    run_op("tool_add", kind=tool.pop("kind", "BALL"))
    for k, v in tool.items():
        setattr(scene.intaglio.tools[0], k, v)
    run_op("operation_add", kind="RASTER")
    op = scene.intaglio.operations[0]
    op.stepover, op.sampling = 2.0, 1.0
    return plane, op


def test_zero_size_tool_is_an_error_and_scene_unchanged(scene, run_op):
    _raster_job(scene, run_op, diameter=0.0)
    before = _state(scene)
    result, message = run_op("compute")
    assert result == {"ERROR"}
    assert "diameter must be positive" in message and "Raster finish" in message
    assert _state(scene) == before and "Toolpaths" not in bpy.data.collections


def test_corner_radius_above_radius_is_an_error(scene, run_op):
    _raster_job(scene, run_op, kind="BULL", diameter=4.0, corner_radius=3.0)
    result, message = run_op("compute")
    assert result == {"ERROR"} and "larger than the cutter radius" in message


def test_non_mesh_source_is_an_error_naming_it(scene, run_op):
    _, op = _raster_job(scene, run_op)
    bpy.ops.object.text_add()
    text = bpy.context.active_object
    text.name = "Label"
    op.sources.add().object = text
    before = _state(scene)
    result, message = run_op("compute")
    assert result == {"ERROR"} and "'Label' is a font object, not a mesh" in message
    assert _state(scene) == before


def test_missing_tool_is_an_error(scene, run_op):
    _, op = _raster_job(scene, run_op)
    op.tool_name = "Gone"
    result, message = run_op("compute")
    assert result == {"ERROR"} and "uses tool 'Gone', which is not in the tool library" in message


def test_compute_writes_a_toolpath_and_recompute_replaces(scene, run_op):
    plane, op = _raster_job(scene, run_op)
    assert run_op("compute")[0] == {"FINISHED"}
    objs = list(bpy.data.collections["Toolpaths"].objects)
    assert len(objs) == 1 and objs[0]["intaglio_operation"] == "Raster finish"
    assert len(objs[0].data.splines) > 0
    # A second compute replaces, never duplicates.
    assert run_op("compute")[0] == {"FINISHED"}
    assert len(bpy.data.collections["Toolpaths"].objects) == 1


def test_tapered_tool_computes_a_raster_finish(scene, run_op):
    """A tapered ball nose from the library: its fields reach cam's Tool, and the raster
    finish over a dome rests the tapered cutter on it (heights = the engine's drop-cutter)."""
    import numpy as np

    import intaglio_native as ig

    scene.unit_settings.scale_length = 0.001  # 1 BU = 1 mm
    bpy.ops.mesh.primitive_uv_sphere_add(radius=10.0, segments=32, ring_count=16, location=(0, 0, -10))
    dome = bpy.context.active_object
    _select_only(dome)
    assert run_op("tool_add", kind="TAPERED")[0] == {"FINISHED"}
    tool = scene.intaglio.tools[0]
    assert tool.kind == "TAPERED" and tool.name == "Tapered Ball 6 mm r0.25 5°"
    tool.diameter, tool.tip_radius, tool.taper_angle, tool.flute_length = 6.35, 0.25, 3.0, 30.0
    cam_tool = tool.to_tool()
    assert cam_tool.kind == "TAPERED"
    assert (cam_tool.diameter, cam_tool.tip_radius, cam_tool.taper_angle) == pytest.approx((6.35, 0.25, 3.0))
    run_op("operation_add", kind="RASTER")
    op = scene.intaglio.operations[0]
    op.stepover, op.sampling = 1.5, 0.5
    op.max_depth_of_cut = 1000.0  # this checks the cutter's geometry, cam/layers.py its own tests
    result, message = run_op("compute")
    assert result == {"FINISHED"}, message
    objs = list(bpy.data.collections["Toolpaths"].objects)
    assert len(objs) == 1 and len(objs[0].data.splines) > 5
    pts = np.array([tuple(objs[0].matrix_world @ p.co.xyz) for s in objs[0].data.splines for p in s.points])
    # down the dome's steep flanks the finish is still layered (no plunge into the slab's
    # material): where a point is visited more than once, its lowest visit is the finish
    _, group = np.unique(np.round(pts[:, :2], 4), axis=0, return_inverse=True)
    group = group.ravel()
    order = np.lexsort((pts[:, 2], group))
    first = np.ones(len(order), bool)
    first[1:] = group[order][1:] != group[order][:-1]
    pts = pts[order[first]]
    mesh = dome.evaluated_get(bpy.context.evaluated_depsgraph_get()).to_mesh()
    mesh.calc_loop_triangles()
    V = np.array([tuple(dome.matrix_world @ v.co) for v in mesh.vertices])
    T = np.array([tuple(t.vertices) for t in mesh.loop_triangles])
    cutter = ig.TaperedBallCutter(cam_tool.diameter, cam_tool.tip_radius, cam_tool.taper_angle, 30.0)
    expect = ig.drop_cutter(ig.Surface(V, T), cutter, pts[:, :2])
    on_dome = np.isfinite(expect) & (expect > pts[:, 2].min() + 1e-3)
    assert on_dome.sum() > 50
    np.testing.assert_allclose(pts[on_dome, 2], expect[on_dome], atol=1e-4)  # curve points are float32
    # and the tapered cutter is not the ball of its tip: over the dome's flanks it rests higher
    ball = ig.drop_cutter(ig.Surface(V, T), ig.BallCutter(0.5, 30.0), pts[:, :2])
    assert np.mean(expect[on_dome] - ball[on_dome]) > 0.1


def test_a_vertex_far_from_the_origin_is_refused_naming_the_object(scene, run_op):
    # a vertex at z = 1e30 was written out as G0 Z1000000062544918239982387200000
    plane, op = _raster_job(scene, run_op)
    plane.name = "Far"
    plane.data.vertices[0].co.z = 1e30
    before = _state(scene)
    result, message = run_op("compute")
    assert result == {"ERROR"} and "object 'Far' reaches 1e+33 mm from the origin" in message, message
    assert _state(scene) == before


def test_the_unit_scale_is_the_decimal_the_user_typed(scene):
    # Blender keeps scale_length as a float32: 0.001 reads back as 1.0000000475e-3, 0.0475 mm
    # off at 1e6 mm; the scale is snapped to the 7 digits a float32 holds
    from intaglio.scene.units import mm_per_blender_unit

    for typed, mm in ((0.001, 1.0), (1.0, 1000.0), (0.0254, 25.4), (0.01, 10.0)):
        scene.unit_settings.scale_length = typed
        assert mm_per_blender_unit(scene) == mm
    scene.unit_settings.scale_length = 1.0


def test_duplicate_copies_and_remove_takes_the_toolpath_along(scene, run_op):
    plane, op = _raster_job(scene, run_op)
    op.stepover, op.raster_angle = 3.0, 30.0
    assert run_op("compute")[0] == {"FINISHED"}
    assert run_op("operation_duplicate")[0] == {"FINISHED"}
    job = scene.intaglio
    assert [o.name for o in job.operations] == ["Raster finish", "Raster finish 2"] and job.active_operation == 1
    copy = job.operations[1]
    assert (copy.kind, copy.tool_name, copy.stepover, copy.raster_angle) == ("RASTER", op.tool_name, 3.0, 30.0)
    assert [s.object for s in copy.sources] == [plane]
    job.active_operation = 0
    assert run_op("operation_remove")[0] == {"FINISHED"}
    assert [o.name for o in job.operations] == ["Raster finish 2"]
    assert not [o for o in bpy.data.collections["Toolpaths"].objects if o.get("intaglio_operation") == "Raster finish"]
