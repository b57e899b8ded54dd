"""Curve operations through the operators (issue 17): they cut at the depth asked below the
curve's own plane, whatever the scene's unit and wherever the curve lies (a flat curve's
Blender bounding box is a unit tall, its outline is flat, and the depths count from the
outline); bad settings are refused naming the operation, the scene unchanged."""
import importlib

import bpy
import numpy as np
import pytest


def _toolpath_z_mm(scene, name):
    obj = bpy.data.objects[f"{name} toolpath"]
    z = np.array([p.co[2] for s in obj.data.splines for p in s.points])
    return z * scene.unit_settings.scale_length * 1000.0


def _compute_selected(scene, run_op, kind, diameter, **settings):
    """One operation of `kind` on the selected curve (a V-bit or a flat end mill), computed."""
    run_op("tool_add", kind="V" if kind == "VCARVE" else "FLAT")
    scene.intaglio.tools[0].diameter = diameter
    run_op("operation_add", kind=kind)
    op = scene.intaglio.operations[0]
    for key, value in settings.items():
        setattr(op, key, value)
    result, message = run_op("compute")
    assert result == {"FINISHED"}, message
    return op


def _circle_job(scene, run_op, scale, kind, z_mm=0.0, **settings):
    """A 40 mm Bezier circle (the curve a new user draws) with one operation on it."""
    scene.unit_settings.scale_length = scale
    bu = 0.001 / scale  # Blender units per mm
    bpy.ops.curve.primitive_bezier_circle_add(radius=20.0 * bu, location=(0.0, 0.0, z_mm * bu))
    return _compute_selected(scene, run_op, kind, 12.0 if kind == "VCARVE" else 3.0, **settings)


@pytest.mark.parametrize("scale", [0.001, 1.0], ids=["mm scene", "metre scene"])
def test_profile_depth_counts_from_the_curve(scene, run_op, scale):
    op = _circle_job(scene, run_op, scale, "PROFILE", depth=2.0)
    z = _toolpath_z_mm(scene, op.name)
    assert z.min() == pytest.approx(-2.0, abs=1e-4)


@pytest.mark.parametrize("scale", [0.001, 1.0], ids=["mm scene", "metre scene"])
def test_vcarve_max_depth_counts_from_the_curve(scene, run_op, scale):
    op = _circle_job(scene, run_op, scale, "VCARVE", max_depth=3.0)
    z = _toolpath_z_mm(scene, op.name)
    assert z.min() == pytest.approx(-3.0, abs=1e-4)
    assert z.max() <= 1e-4  # nothing above the curve's plane cuts


def test_raised_curve_cuts_below_itself_and_the_stock_top_is_its_plane(scene, run_op, addon):
    op = _circle_job(scene, run_op, 0.001, "POCKET", z_mm=5.0, depth=1.5)
    z = _toolpath_z_mm(scene, op.name)
    assert z.min() == pytest.approx(3.5, abs=1e-4)
    gather = importlib.import_module(f"{addon.__name__}.operators.gather")
    lo, hi = gather.job_stock(bpy.context, [op])
    assert hi[2] == pytest.approx(5.0, abs=1e-6) and lo[2] < hi[2]
    assert hi[0] == pytest.approx(22.0, abs=1e-3)  # the outline's radius plus the 2 mm margin


def test_text_converted_to_a_curve_cuts_like_the_text(scene, run_op):
    scene.unit_settings.scale_length = 0.001
    bpy.ops.object.text_add()
    text = bpy.context.active_object
    text.data.body = "I"
    text.data.size = 20.0
    bpy.ops.object.convert(target="CURVE")
    op = _compute_selected(scene, run_op, "PROFILE", 1.0, depth=2.0)
    assert _toolpath_z_mm(scene, op.name).min() == pytest.approx(-2.0, abs=1e-4)


def test_parameter_errors_name_the_operation_and_leave_the_scene(scene, run_op):
    # Issue 17: "parameter 'depth' must be positive" did not say which operation.
    scene.unit_settings.scale_length = 0.001
    bpy.ops.curve.primitive_bezier_circle_add(radius=20.0)
    run_op("tool_add", kind="FLAT")
    run_op("operation_add", kind="POCKET")
    op = scene.intaglio.operations[0]
    op.name, op.depth = "Clear the dish", 0.0
    before = sorted(o.name for o in bpy.data.objects)
    result, message = run_op("compute")
    assert result == {"ERROR"}
    assert "Error: operation 'Clear the dish': parameter 'depth' must be positive" in message
    op.depth, op.stepover = 1.0, 10.0  # wider than the 6 mm tool: refused, naming it
    result, message = run_op("compute")
    assert result == {"ERROR"} and "operation 'Clear the dish'" in message
    assert f"wider than tool '{scene.intaglio.tools[0].name}' (6 mm)" in message
    assert sorted(o.name for o in bpy.data.objects) == before


def test_dense_poly_curve_vcarves(scene, run_op):
    # Issue 17: a closed poly curve of 30,000 points (a 40 mm circle) did not finish in 120 s.
    scene.unit_settings.scale_length = 0.001
    n = 30_000
    curve = bpy.data.curves.new("Dense circle", "CURVE")
    spline = curve.splines.new("POLY")
    spline.points.add(n - 1)
    t = np.arange(n) * (2 * np.pi / n)
    co = np.stack([20 * np.cos(t), 20 * np.sin(t), np.zeros(n), np.ones(n)], axis=1)
    spline.points.foreach_set("co", co.ravel())
    spline.use_cyclic_u = True
    obj = bpy.data.objects.new("Dense circle", curve)
    scene.collection.objects.link(obj)
    bpy.ops.object.select_all(action="DESELECT")
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    op = _compute_selected(scene, run_op, "VCARVE", 12.0, max_depth=3.0)
    z = _toolpath_z_mm(scene, op.name)
    assert z.min() == pytest.approx(-3.0, abs=1e-4) and len(z) < 100_000
