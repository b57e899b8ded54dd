"""Simulate: the computed toolpaths become a 'Stock (simulated)' mesh coloured by deviation."""
import bpy
import numpy as np
import pytest


def raster_job(scene, run_op, **settings):
    """A raster finish of a 20 mm sphere, computed (settings: the operation's, over the defaults)."""
    scene.unit_settings.scale_length = 0.001
    bpy.ops.mesh.primitive_uv_sphere_add(radius=10.0, segments=32, ring_count=16, location=(0, 0, -10))
    run_op("tool_add", kind="BALL")
    run_op("operation_add", kind="RASTER")
    op = scene.intaglio.operations[0]
    for key, value in dict(dict(stepover=1.5, sampling=0.5), **settings).items():
        setattr(op, key, value)
    assert run_op("compute")[0] == {"FINISHED"}
    return scene.intaglio


@pytest.fixture
def computed_job(scene, run_op):
    return raster_job(scene, run_op)


@pytest.mark.parametrize("method", ["FAST", "EXACT"])
def test_simulate_makes_a_coloured_stock_mesh(scene, run_op, method):
    # booleans are slow: for EXACT a coarse raster in one layer is enough to check the plumbing
    coarse = dict(stepover=6.0, sampling=3.0, tolerance=0.2, max_depth_of_cut=100.0) if method == "EXACT" else {}
    computed_job = raster_job(scene, run_op, **coarse)
    computed_job.sim_method = method
    computed_job.sim_resolution = 0.5
    result, message = run_op("simulate")
    assert result == {"FINISHED"}, message
    obj = bpy.data.objects["Stock (simulated)"]
    assert obj.users_collection[0].name == "Simulation"
    me = obj.data
    assert len(me.polygons) > 100
    colours = np.empty(len(me.vertices) * 4, dtype=np.float32)
    me.color_attributes["deviation"].data.foreach_get("color", colours)
    assert np.isfinite(colours).all()
    # and the user sees them: the active colour, a material reading it, the viewports' shading
    assert me.color_attributes.active_color_name == "deviation"
    nodes = me.materials[0].node_tree.nodes
    assert any(n.type == "ATTRIBUTE" and n.attribute_name == "deviation" and n.outputs["Color"].is_linked
               for n in nodes)
    assert computed_job.id_data.display.shading.color_type == "VERTEX"
    views = [sp for scr in bpy.data.screens for a in scr.areas for sp in a.spaces if sp.type == "VIEW_3D"]
    assert views and all(sp.shading.color_type == "VERTEX" for sp in views)
    # The stock spans the sphere's XY bounds plus the margin, top at the sphere's top (z = 0).
    co = np.empty(len(me.vertices) * 3)
    me.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    assert co[:, 2].max() == pytest.approx(0.0, abs=0.6)
    assert co[:, 0].min() == pytest.approx(-12.0, abs=0.6)
    # A second run replaces the mesh.
    if method == "FAST":
        assert run_op("simulate")[0] == {"FINISHED"}
    assert [o.name for o in bpy.data.collections["Simulation"].objects] == ["Stock (simulated)"]


def test_simulate_needs_computed_toolpaths(scene, run_op):
    bpy.ops.mesh.primitive_cube_add()
    run_op("tool_add", kind="BALL")
    run_op("operation_add", kind="RASTER")
    result, message = run_op("simulate")
    assert result == {"ERROR"} and "has no toolpath yet: compute it first" in message
    assert "Simulation" not in bpy.data.collections


def test_huge_grid_is_refused(computed_job, run_op):
    computed_job.sim_resolution = 0.005
    computed_job.stock_mode = "EXPLICIT"
    computed_job.stock_size = (5000.0, 5000.0, 500.0)
    result, message = run_op("simulate")
    assert result == {"ERROR"} and "choose a coarser resolution" in message
