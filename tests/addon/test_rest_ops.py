"""The operations above one in the job are the stock it starts from (operators/gather.py
fills OperationInputs.previous_toolpaths, operators/runner.py uses the toolpaths computed
in the same run): a REST finish needs them and says so."""
import bpy


def _select_only(*objects):
    bpy.ops.object.select_all(action="DESELECT")
    for o in objects:
        o.select_set(True)
    bpy.context.view_layer.objects.active = objects[0]


def _job(scene, run_op):
    bpy.ops.mesh.primitive_plane_add(size=0.05)  # 50 mm
    plane = bpy.context.active_object
    _select_only(plane)
    job = scene.intaglio
    run_op("tool_add", kind="BALL")
    run_op("tool_add", kind="BALL")
    job.tools[0].diameter, job.tools[1].diameter = 6.0, 2.0
    for kind, tool in (("RASTER", 0), ("REST", 1)):
        run_op("operation_add", kind=kind)
        op = job.operations[-1]
        op.tool_name = job.tools[tool].name
        op.stepover, op.sampling = 2.0, 1.0
    return job


def test_rest_first_in_the_job_is_an_error(scene, run_op):
    job = _job(scene, run_op)
    job.operations[0].enabled = False
    job.active_operation = 1
    result, message = run_op("compute")
    assert result == {"ERROR"} and "no operation above it" in message


def test_rest_needs_the_toolpaths_above(scene, run_op):
    job = _job(scene, run_op)
    job.active_operation = 1
    result, message = run_op("compute")
    assert result == {"ERROR"} and "'Raster finish' has no toolpath yet" in message
    # Compute All computes the raster first and hands its toolpath on
    assert run_op("compute_all")[0] == {"FINISHED"}
    # then the rest alone reads the raster back from the scene
    assert run_op("compute")[0] == {"FINISHED"}
    names = {o["intaglio_operation"] for o in bpy.data.collections["Toolpaths"].objects}
    assert "Raster finish" in names
