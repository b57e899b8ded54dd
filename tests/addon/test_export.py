"""Export G-code from the scene: the toolpath curves the user sees, in operation order."""
import importlib
from pathlib import Path

import bpy
import numpy as np
import pytest


@pytest.fixture
def job_with_toolpaths(scene, addon, run_op):
    writers = importlib.import_module(f"{addon.__name__}.scene.writers")
    scene.unit_settings.scale_length = 0.001  # 1 BU = 1 mm
    bpy.ops.mesh.primitive_plane_add(size=40.0, location=(0, 0, -1))
    run_op("tool_add", kind="BALL")
    run_op("tool_add", kind="FLAT")
    job = scene.intaglio
    job.tools[1].number = 2
    for name, tool in (("First", 0), ("Second", 1)):
        run_op("operation_add", kind="RASTER")
        op = job.operations[-1]
        op.name, op.tool_name = name, job.tools[tool].name
    writers.write_toolpath(scene, "First", [np.array([[-10, -10, -1], [10, -10, -1.5], [10, 10, -1]], float)])
    writers.write_toolpath(scene, "Second", [np.array([[0, 0, -2], [5, 0, -2]], float),
                                             np.array([[5, 1, -2], [0, 1, -2]], float)], [False, True])
    return job


def test_export_writes_one_program_in_order(job_with_toolpaths, run_op, tmp_path):
    path = tmp_path / "job.ngc"
    result, message = run_op("export_gcode", filepath=str(path))
    assert result == {"FINISHED"}, message
    text = path.read_text()
    lines = text.splitlines()
    assert lines[0] == "%" and lines[-1] == "%"
    assert "G21" in text and "G90" in text
    assert text.index("T1 M6") < text.index("T2 M6")
    assert "e-" not in text.lower().replace("ramp", "")  # no exponent numbers


def test_export_honours_the_program_zero(job_with_toolpaths, run_op, tmp_path):
    job = job_with_toolpaths
    job.program_zero = "STOCK_CORNER"
    path = tmp_path / "corner.ngc"
    assert run_op("export_gcode", filepath=str(path))[0] == {"FINISHED"}
    # The stock spans the plane (40 mm) plus the 2 mm margin: its corner is (-22, -22), top z = -1.
    assert "X12" in path.read_text()  # x = -10 is 12 mm from the corner


def test_unwritable_path_is_an_error_and_leaves_no_file(job_with_toolpaths, run_op, tmp_path):
    path = tmp_path / "missing-folder" / "job.ngc"
    result, message = run_op("export_gcode", filepath=str(path))
    assert result == {"ERROR"} and "missing-folder" in message
    assert not path.exists() and not path.parent.exists()


def test_tool_without_feed_is_an_error(job_with_toolpaths, run_op, tmp_path):
    job_with_toolpaths.tools[1].feed = 0.0
    path = tmp_path / "job.ngc"
    result, message = run_op("export_gcode", filepath=str(path))
    assert result == {"ERROR"} and "has no feed rate" in message
    assert list(tmp_path.iterdir()) == []


def test_operation_without_toolpath_is_an_error(job_with_toolpaths, run_op, tmp_path):
    bpy.data.objects.remove(bpy.data.objects["Second toolpath"])
    result, message = run_op("export_gcode", filepath=str(tmp_path / "job.ngc"))
    assert result == {"ERROR"} and "operation 'Second' has no toolpath yet: compute it first" in message
    assert list(tmp_path.iterdir()) == []


def test_existing_file_is_kept_when_export_fails(job_with_toolpaths, run_op, tmp_path):
    path = tmp_path / "job.ngc"
    path.write_text("old program\n")
    job_with_toolpaths.tools[0].plunge_feed = 0.0
    result, _ = run_op("export_gcode", filepath=str(path))
    assert result == {"ERROR"} and path.read_text() == "old program\n"


def test_empty_job_cannot_export(scene):
    with pytest.raises(RuntimeError, match="No enabled operations to export"):
        bpy.ops.intaglio.export_gcode(filepath="/tmp/never.ngc")
    assert not Path("/tmp/never.ngc").exists()


def test_export_without_a_path_in_an_unsaved_file_refuses_and_writes_nothing(job_with_toolpaths, run_op, tmp_path,
                                                                             monkeypatch):
    # Issue 17: the job's Output "//intaglio.ngc" in a file never saved once wrote intaglio.ngc
    # into the process's working folder. Without a file browser to ask with, it now refuses.
    monkeypatch.chdir(tmp_path)
    assert bpy.data.filepath == "" and job_with_toolpaths.output_path == "//intaglio.ngc"
    result, message = run_op("export_gcode")
    assert result == {"ERROR"} and "relative to the .blend file, which has not been saved" in message
    assert bpy.app.background
    with pytest.raises(RuntimeError, match="has not been saved"):
        bpy.ops.intaglio.export_gcode("INVOKE_DEFAULT")  # headless: no browser, the same refusal
    job_with_toolpaths.output_path = ""
    result, message = run_op("export_gcode")
    assert result == {"ERROR"} and "no output file" in message
    result, message = run_op("export_gcode", filepath="job.ngc")
    assert result == {"ERROR"} and "'job.ngc' is a relative path" in message
    assert list(tmp_path.iterdir()) == []


def test_export_to_the_jobs_output_beside_the_saved_file(job_with_toolpaths, run_op, tmp_path):
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "job.blend"))
    result, message = run_op("export_gcode")
    assert result == {"FINISHED"}, message
    assert (tmp_path / "intaglio.ngc").read_text().startswith("%")
