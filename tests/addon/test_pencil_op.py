"""Pencil passes through the add-on: the kind and its settings reach cam, Compute All writes the
crease pass after the finish above it (whose stock it layers against), too high a crease angle
gives an empty toolpath with a warning, and a bad setting is an error that writes nothing."""
import bpy
import numpy as np


def _valley_job(scene, run_op):
    """A V valley 40 x 30 mm along Y, walls 30 degrees, its crease at x = 0, z = -6; a 6 mm ball
    finish, then a 1 mm ball pencil."""
    scene.unit_settings.scale_length = 0.001  # 1 BU = 1 mm
    s = np.tan(np.radians(30.0))
    verts = [(-20, -15, -6 + 20 * s), (0, -15, -6), (20, -15, -6 + 20 * s),
             (-20, 15, -6 + 20 * s), (0, 15, -6), (20, 15, -6 + 20 * s)]
    mesh = bpy.data.meshes.new("Valley")
    mesh.from_pydata(verts, [], [(0, 1, 4, 3), (1, 2, 5, 4)])
    obj = bpy.data.objects.new("Valley", mesh)
    scene.collection.objects.link(obj)
    bpy.ops.object.select_all(action="DESELECT")
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    job = scene.intaglio
    job.stock_mode = "EXPLICIT"
    job.stock_origin, job.stock_size = (-20.0, -15.0, -8.0), (40.0, 30.0, 8.0)
    run_op("tool_add", kind="BALL")
    run_op("tool_add", kind="BALL")
    job.tools[0].diameter, job.tools[1].diameter = 6.0, 1.0
    for kind, tool in (("RASTER", 0), ("PENCIL", 1)):
        assert run_op("operation_add", kind=kind)[0] == {"FINISHED"}
        op = job.operations[-1]
        op.tool_name = job.tools[tool].name
        op.stepover, op.sampling = 2.0, 1.0
        op.max_depth_of_cut = 10.0
    return job, job.operations[-1]


def _toolpath_points(name):
    obj = next(o for o in bpy.data.collections["Toolpaths"].objects if o["intaglio_operation"] == name)
    return np.array([p.co[:3] for s in obj.data.splines for p in s.points])


def test_pencil_runs_the_crease_after_the_finish(scene, run_op):
    job, op = _valley_job(scene, run_op)
    params = op.params()
    assert params["pencil_angle"] == 20.0 and params["pencil_spacing"] is None
    result, message = run_op("compute_all")
    assert result == {"FINISHED"}, message
    pts = _toolpath_points(op.name)
    # the 1 mm ball sits 0.5 / sin(60) - 0.5 above the crease, right over it, along its length
    assert np.abs(pts[:, 0]).max() <= 0.005
    assert np.abs(pts[:, 2] - (-6.0 + 0.5 / np.sin(np.radians(60.0)) - 0.5)).max() <= 0.005
    assert pts[:, 1].min() <= -13.0 and pts[:, 1].max() >= 13.0


def test_pencil_with_no_crease_that_sharp_warns(scene, run_op, capfd):
    job, op = _valley_job(scene, run_op)
    op.pencil_angle = 70.0  # the valley bends 60 degrees
    result, message = run_op("compute_all")
    assert result == {"FINISHED"}, message  # the raster is written; the pencil's is empty (a warning)
    assert not len(_toolpath_points(op.name))
    assert "'Pencil' produced no toolpath: no crease in the region bends 70 degrees" in capfd.readouterr().out


def test_pencil_bad_setting_writes_nothing(scene, run_op):
    job, op = _valley_job(scene, run_op)
    job.operations[0].enabled = False
    op.pencil_spacing = 1e-4  # a 1e-4 mm grid over the stock: far too many points
    result, message = run_op("compute")
    assert result == {"ERROR"} and "raise the grid spacing" in message
    assert "Toolpaths" not in bpy.data.collections or not bpy.data.collections["Toolpaths"].objects
