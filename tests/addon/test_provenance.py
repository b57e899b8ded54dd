"""Export writes only what was computed from the current tool, settings, objects and stock
above (operators/provenance.py), naming the first operation that is out of date; the tool's
feeds and name are read at export and never make a toolpath stale; renaming a tool or an
operation keeps the links; the panel marks operations whose tool or settings changed."""
import bpy
import pytest


@pytest.fixture
def job(scene, run_op):
    """A 40 mm dome (sphere cap) finished by a 6 mm ball raster, then a 2 mm ball rest pass."""
    scene.unit_settings.scale_length = 0.001  # 1 BU = 1 mm
    bpy.ops.mesh.primitive_uv_sphere_add(radius=20.0, segments=24, ring_count=12, location=(0.0, 0.0, -17.0))
    dome = bpy.context.active_object
    job = scene.intaglio
    job.stock_mode = "EXPLICIT"
    job.stock_origin, job.stock_size = (-22.0, -22.0, -6.0), (44.0, 44.0, 9.0)
    run_op("tool_add", kind="BALL")
    run_op("tool_add", kind="BALL")
    job.tools[0].diameter, job.tools[1].diameter = 6.0, 2.0
    for kind, tool in (("RASTER", 0), ("REST", 1)):
        bpy.ops.object.select_all(action="DESELECT")
        dome.select_set(True)
        assert run_op("operation_add", kind=kind)[0] == {"FINISHED"}
        op = job.operations[-1]
        op.tool_name = job.tools[tool].name
        op.stepover, op.sampling = 2.0, 1.0
    assert run_op("compute_all")[0] == {"FINISHED"}
    return job


def _export(run_op, tmp_path):
    return run_op("export_gcode", filepath=str(tmp_path / "job.ngc"))


def test_current_job_exports(job, run_op, tmp_path):
    result, message = _export(run_op, tmp_path)
    assert result == {"FINISHED"}, message


def test_tool_shape_change_makes_it_stale_feed_does_not(job, run_op, tmp_path):
    panels = bpy.types.INTAGLIO_UL_operations.__module__
    provenance = __import__(panels.rsplit(".", 1)[0] + ".operators.provenance", fromlist=["looks_stale"])
    job.tools[0].feed = 800.0  # read at export
    assert not provenance.looks_stale(job, job.operations[0])
    assert _export(run_op, tmp_path)[0] == {"FINISHED"}
    assert "F800" in (tmp_path / "job.ngc").read_text()
    job.tools[0].diameter = 4.0
    assert provenance.looks_stale(job, job.operations[0])
    result, message = _export(run_op, tmp_path)
    assert result == {"ERROR"} and "'Raster finish' is out of date: its tool's shape or size changed" in message
    assert run_op("compute_all")[0] == {"FINISHED"}
    assert not provenance.looks_stale(job, job.operations[0])
    assert _export(run_op, tmp_path)[0] == {"FINISHED"}


def test_settings_objects_and_the_operations_above(job, run_op, tmp_path):
    raster, rest = job.operations
    raster.stepover = 1.5
    result, message = _export(run_op, tmp_path)
    assert result == {"ERROR"} and "'Raster finish' is out of date: its settings changed" in message
    job.active_operation = 0
    assert run_op("compute")[0] == {"FINISHED"}  # the raster alone: the rest pass above it is now stale
    result, message = _export(run_op, tmp_path)
    assert result == {"ERROR"} and "'Rest finish' is out of date: an operation above it" in message
    assert run_op("compute_all")[0] == {"FINISHED"}
    bpy.data.objects["Sphere"].location.z += 0.5  # the model moved
    result, message = _export(run_op, tmp_path)
    assert result == {"ERROR"} and "'Raster finish' is out of date: its objects" in message


def test_file_unchanged_when_export_is_refused(job, run_op, tmp_path):
    assert _export(run_op, tmp_path)[0] == {"FINISHED"}
    before = (tmp_path / "job.ngc").read_bytes()
    job.operations[1].rest_threshold = 0.2
    assert _export(run_op, tmp_path)[0] == {"ERROR"}
    assert (tmp_path / "job.ngc").read_bytes() == before


def test_renaming_keeps_links(job, run_op, tmp_path):
    tool = job.tools[0]
    tool.name = "Big ball"
    assert job.operations[0].tool_name == "Big ball"
    tool.name = job.tools[1].name  # a name another tool has: made unique, links follow
    assert tool.name != job.tools[1].name and job.operations[0].tool_name == tool.name
    assert job.operations[1].tool_name == job.tools[1].name
    job.operations[0].name = "Dome finish"
    names = {o["intaglio_operation"] for o in bpy.data.collections["Toolpaths"].objects}
    assert names == {"Dome finish", "Rest finish"}
    result, message = _export(run_op, tmp_path)  # still current: names do not shape a toolpath
    assert result == {"FINISHED"}, message
