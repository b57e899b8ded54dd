"""Scene hand-off speed: a 1M-triangle mesh object to (N,3)/(M,3) arrays.

Compares our foreach_get path (scene/mesh.py) with the per-element Python
loop a naive add-on would write, in the same run, and prints the ratio.
Run: make bench (or PYTHONPATH=build/pkgroot .venv/bin/python bench/bench_scene_handoff.py)
"""
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp())
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "examples"))

import bpy  # noqa: E402
import numpy as np  # noqa: E402

from demo import mesh_object  # noqa: E402


def load_scene_mesh_module():
    pkg_root = ROOT / "build" / "pkgroot"
    pkg_root.mkdir(parents=True, exist_ok=True)
    if not (pkg_root / "intaglio").exists():
        (pkg_root / "intaglio").symlink_to(ROOT, target_is_directory=True)
    sys.path.insert(0, str(pkg_root))
    from intaglio.scene import mesh  # bpy-facing, but needs no registration

    return mesh


def grid(n):
    x = np.linspace(0, 100, n + 1)
    X, Y = np.meshgrid(x, x)
    verts = np.column_stack([X.ravel(), Y.ravel(), np.sin(X.ravel() / 7) * np.cos(Y.ravel() / 5)])
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    quads = np.column_stack([a, b, c, d])
    return verts, quads


def quad_mesh_object(name, verts, quads):
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(verts))
    mesh.vertices.foreach_set("co", verts.astype(np.float32).ravel())
    mesh.loops.add(4 * len(quads))
    mesh.loops.foreach_set("vertex_index", quads.ravel().astype(np.int32))
    mesh.polygons.add(len(quads))
    mesh.polygons.foreach_set("loop_start", np.arange(0, 4 * len(quads), 4, dtype=np.int32))
    mesh.update(calc_edges=True)
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def naive(obj, depsgraph):
    ev = obj.evaluated_get(depsgraph)
    me = ev.to_mesh()
    me.calc_loop_triangles()
    mw = ev.matrix_world
    verts = [tuple(mw @ v.co) for v in me.vertices]
    tris = [tuple(t.vertices) for t in me.loop_triangles]
    ev.to_mesh_clear()
    return np.array(verts) * 1000.0, np.array(tris)


def main():
    mesh_mod = load_scene_mesh_module()
    bpy.ops.wm.read_homefile(use_empty=True)
    n = 708  # 708^2 quads = 1.0M triangles
    obj = quad_mesh_object("Relief", *grid(n))
    obj.rotation_euler = (0.1, 0.2, 0.3)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    scene = bpy.context.scene
    t0 = time.perf_counter()
    v, t = mesh_mod.mesh_arrays([obj], depsgraph, scene)
    ours = time.perf_counter() - t0
    t0 = time.perf_counter()
    v2, t2 = naive(obj, depsgraph)
    theirs = time.perf_counter() - t0
    assert np.array_equal(t, t2), "triangles differ"
    assert np.allclose(v, v2, rtol=0, atol=0.02), "vertices differ"  # mathutils multiplies in float32
    print(f"scene hand-off: {len(t):,} triangles, {len(v):,} vertices")
    print(f"  ours (foreach_get + numpy): {ours:.3f} s")
    print(f"  per-element Python loop:    {theirs:.3f} s")
    print(f"  ratio: ours is {theirs / ours:.1f}x faster")


if __name__ == "__main__":
    main()
