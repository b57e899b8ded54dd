"""Waterline speed against opencamlib's Waterline on the same mesh, sampling and thread count.

    python bench/bench_waterline.py [--subdiv 2] [--sampling 0.5] [--threads 2] [--levels 6]

The mesh is Blender's Suzanne (bpy.ops.mesh.primitive_monkey_add, scaled to 55 mm wide)
with a Subdivision Surface modifier applied, or a torus when bpy is missing. Both engines
compute the same levels with a ball cutter of 6 mm; ocl's cutter is given a length of 500 mm
(ours has a shaft without end). Ours also refines to `tolerance` (default 0.01 mm), which
ocl's Waterline does not do. Prints the times and the ratio ocl / ours; also loop counts and
the Hausdorff distance between the two results as a sanity check.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import intaglio_native as ig

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "fixtures"))
from meshes import torus_mesh  # noqa: E402


def suzanne(subdiv: int):
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.mesh.primitive_monkey_add(size=2)
    obj = bpy.context.object
    if subdiv > 0:
        mod = obj.modifiers.new("subsurf", "SUBSURF")
        mod.levels = subdiv
        mod.render_levels = subdiv
    dg = bpy.context.evaluated_depsgraph_get()
    mesh = obj.evaluated_get(dg).to_mesh()
    mesh.calc_loop_triangles()
    V = np.array([v.co[:] for v in mesh.vertices], float) * 20.0
    T = np.array([t.vertices[:] for t in mesh.loop_triangles], np.int64)
    return V, T


def torus():
    return torus_mesh(nu=400, nv=200, tilt=0.5)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--subdiv", type=int, default=2)
    ap.add_argument("--sampling", type=float, default=0.5)
    ap.add_argument("--tolerance", type=float, default=0.01)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--levels", type=int, default=6)
    ap.add_argument("--adaptive", action="store_true", help="also time ocl's AdaptiveWaterline (slow)")
    args = ap.parse_args()
    import opencamlib as ocl

    try:
        V, T = suzanne(args.subdiv)
        name = f"Suzanne, subdivision {args.subdiv}"
    except ImportError:
        V, T = torus()
        name = "torus"
    surface = ig.Surface(V, T)
    stl = ocl.STLSurf()
    for a, b, c in T:
        stl.addTriangle(ocl.Triangle(ocl.Point(*V[a]), ocl.Point(*V[b]), ocl.Point(*V[c])))
    lo, hi = V[:, 2].min(), V[:, 2].max()
    levels = np.linspace(lo + 0.5, hi - 0.5, args.levels)
    ours_cutter = ig.BallCutter(6.0, 20.0)
    ocl_cutter = ocl.BallCutter(6.0, 500.0)
    print(f"{name}: {len(T)} triangles, {args.levels} levels, sampling {args.sampling} mm, "
          f"{args.threads} threads (ocl max_threads {ocl.max_threads()})")

    t0 = time.perf_counter()
    ours = [ig.waterline(surface, ours_cutter, float(z), args.sampling, args.tolerance, threads=args.threads)
            for z in levels]
    t_ours = time.perf_counter() - t0

    t0 = time.perf_counter()
    theirs = []
    for z in levels:
        w = ocl.Waterline()
        w.setSTL(stl)
        w.setCutter(ocl_cutter)
        w.setSampling(args.sampling)
        w.setThreads(args.threads)
        w.setZ(float(z))
        w.run()
        theirs.append([np.array([[p.x, p.y, p.z] for p in loop]) for loop in w.getLoops()])
    t_ocl = time.perf_counter() - t0

    try:
        import shapely
        from shapely.geometry import MultiLineString

        def hd(A, B):
            la = MultiLineString([np.vstack([L[:, :2], L[:1, :2]]) for L in A])
            lb = MultiLineString([np.vstack([L[:, :2], L[:1, :2]]) for L in B])
            return max(float(shapely.distance(lb, shapely.points(np.concatenate(A)[:, :2])).max()),
                       float(shapely.distance(la, shapely.points(np.concatenate(B)[:, :2])).max()))
    except ImportError:
        hd = None
    for z, a, b in zip(levels, ours, theirs):
        extra = f", Hausdorff {hd(a, b):.3f} mm" if hd and a and b else ""
        print(f"  z {z:8.3f}: loops ours {len(a)} ({sum(len(L) for L in a)} points), "
              f"ocl {len(b)} ({sum(len(L) for L in b)} points){extra}")
    print(f"ours {t_ours:.3f} s, opencamlib Waterline {t_ocl:.3f} s: ratio {t_ocl / t_ours:.1f}x")
    if args.adaptive:
        t0 = time.perf_counter()
        for z in levels:
            w = ocl.AdaptiveWaterline()
            w.setSTL(stl)
            w.setCutter(ocl_cutter)
            w.setSampling(args.sampling)
            w.setMinSampling(args.sampling / 8)
            w.setThreads(args.threads)
            w.setZ(float(z))
            w.run()
        t_ad = time.perf_counter() - t0
        print(f"opencamlib AdaptiveWaterline (min sampling {args.sampling / 8:g} mm) {t_ad:.3f} s: "
              f"ratio {t_ad / t_ours:.1f}x")


if __name__ == "__main__":
    main()
