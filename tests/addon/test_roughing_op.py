"""3D roughing through the add-on: its own parameters reach cam, Compute writes the toolpath,
the whole stock box is worked (not only the model's footprint), Export writes it."""
import bpy
import numpy as np


def _rough_job(scene, run_op):
    scene.unit_settings.scale_length = 0.001  # 1 BU = 1 mm
    bpy.ops.mesh.primitive_uv_sphere_add(radius=10.0, location=(0.0, 0.0, -10.0))  # a dome, top at z = 0
    job = scene.intaglio
    job.stock_mode = "EXPLICIT"
    job.stock_origin = (-20.0, -15.0, -8.0)
    job.stock_size = (40.0, 30.0, 8.0)
    run_op("tool_add", kind="FLAT")
    assert run_op("operation_add", kind="ROUGHING")[0] == {"FINISHED"}
    op = job.operations[-1]
    op.rough_stepdown, op.rough_stepover, op.rough_stock_to_leave, op.sampling = 3.0, 2.0, 0.5, 0.5
    return job, op


def test_roughing_parameters_compute_and_export(scene, run_op, tmp_path):
    job, op = _rough_job(scene, run_op)
    params = op.params()
    assert (params["stepdown"], params["stepover"], params["stock_to_leave"]) == (3.0, 2.0, 0.5)
    assert params["terrace"] is False
    result, message = run_op("compute")
    assert result == {"FINISHED"}, message
    obj = bpy.data.collections["Toolpaths"].objects[0]
    pts = np.array([p.co[:3] for s in obj.data.splines for p in s.points])  # BU = mm
    assert len(pts) > 0
    # The stock box, not the dome's footprint (the dome is 20 mm across): the tool's centre goes
    # out to the stock's edges.
    assert pts[:, 0].min() <= -20.0 and pts[:, 0].max() >= 20.0
    assert pts[:, 1].min() <= -15.0 and pts[:, 1].max() >= 15.0
    path = tmp_path / "rough.ngc"
    result, message = run_op("export_gcode", filepath=str(path))
    assert result == {"FINISHED"}, message
    assert "G1" in path.read_text()


def test_roughing_with_a_ball_nose_is_refused(scene, run_op):
    job, op = _rough_job(scene, run_op)
    job.tools[0].kind = "BALL"
    result, message = run_op("compute")
    assert result == {"ERROR"} and "flat or bull end mill" in message
    assert "Toolpaths" not in bpy.data.collections or not bpy.data.collections["Toolpaths"].objects


def test_batch_job_roughs_before_the_finish(scene, tmp_path):
    """examples/batch_job.py --rough: a ROUGHING operation with a flat end mill, before the raster finish."""
    import importlib.util
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    spec = importlib.util.spec_from_file_location("intaglio_demo", root / "examples" / "demo.py")
    demo = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(demo)
    V, T = demo.relief_arrays(size_x=40.0, size_y=30.0, step=1.0, depth=5.0)
    stl = tmp_path / "relief.stl"
    with open(stl, "w") as f:  # ASCII STL, mm
        f.write("solid relief\n")
        for tri in T:
            a, b, c = V[tri]
            n = np.cross(b - a, c - a)
            n = n / (np.linalg.norm(n) or 1.0)
            f.write(f"facet normal {n[0]} {n[1]} {n[2]}\nouter loop\n")
            for p in (a, b, c):
                f.write(f"vertex {p[0]} {p[1]} {p[2]}\n")
            f.write("endloop\nendfacet\n")
        f.write("endsolid relief\n")
    sys.path.insert(0, str(root / "examples"))
    try:
        import batch_job
    finally:
        sys.path.pop(0)
    out = tmp_path / "job.ngc"
    batch_job.main(["--stl", str(stl), "--rough", "6", "--stepover", "1.5", "--simulate", "NONE", "--out", str(out)])
    job = bpy.context.scene.intaglio
    assert [op.kind for op in job.operations] == ["ROUGHING", "RASTER"]
    text = out.read_text()
    assert text.index("[ROUGHING]") < text.index("[RASTER]") and text.index("T3 M6") < text.index("T1 M6")
