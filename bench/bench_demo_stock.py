"""The simulated stock of the demo relief job: folds and depth below the model (issue 14).

Builds the relief part of examples/demo.py's job without Blender: the relief mesh
(relief_arrays), the slab (STOCK_CORNER, STOCK_SIZE) and the relief operations of
DEMO_OPERATIONS (3D roughing inside RELIEF_BOUNDARY, then the ball raster, the pencil
and the rest pass inside the relief's footprint plus the 3 mm margin, each knowing the
toolpaths above it), through cam.operations.compute with the add-on's default
settings; then simulates them with cam.simulate.simulate_stock as the add-on's
Simulate does and prints, per resolution and simplification:

- faces over the relief (centroid inside the relief's 100 x 80 mm footprint, below
  the slab's top and above its bottom) and how many of them face down (normal z < 0);
- the deepest top vertex below the model (intaglio_native.deviation) and how many lie
  more than 0.02 mm below it.

Run: PYTHONPATH=build/pyengine:build/pkgroot python bench/bench_demo_stock.py
     [--cache /tmp/demo_toolpaths.pkl] [--window x0 y0 x1 y1] [--runs 0.25:1e-3,0.1:0]
"""
from __future__ import annotations

import argparse
import pickle
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "examples"))

from demo import DEMO_OPERATIONS, DEMO_TOOLS, STOCK_CORNER, STOCK_SIZE, RELIEF_BOUNDARY, relief_arrays  # noqa: E402

from intaglio.cam import operations  # noqa: E402
from intaglio.cam.operations import OperationInputs  # noqa: E402
from intaglio.cam.tools import Tool  # noqa: E402

# The add-on's defaults (properties.py IntaglioOperation.params) for what DEMO_OPERATIONS leaves unset.
DEFAULTS = dict(stepover=0.5, sampling=0.2, tolerance=0.01, raster_angle=0.0, pattern="ZIGZAG", stock_to_leave=0.0,
                limit_depth=False, min_z=-10.0, max_z=0.0, stepdown=1.0, climb=True, max_depth_of_cut=None,
                off_model="SKIP", floor_z=None, rest_threshold=0.1, pencil_angle=20.0, pencil_spacing=None)
ROUGH_DEFAULTS = dict(stepdown=2.0, stepover=2.4, stock_to_leave=0.5, ramp_angle=3.0, terrace=False)
RELIEF_KINDS = ("ROUGHING", "RASTER", "PENCIL", "REST")
MARGIN = 3.0  # the demo job's stock_margin
SAFE = 5.0  # the job's default safe height above the stock top
RELIEF_FOOTPRINT = (0.0, 0.0, 100.0, 80.0)


def demo_tools() -> dict[str, Tool]:
    out = {}
    for kind, name, number, diameter, extra in DEMO_TOOLS:
        corner = diameter / 2 if kind == "BALL" else extra.get("corner_radius", 0.0)
        out[name] = Tool(name=name, kind=kind, number=number, diameter=diameter, corner_radius=corner,
                         **{k: v for k, v in extra.items() if k != "corner_radius"})
    return out


def demo_stock() -> tuple[np.ndarray, np.ndarray]:
    lo = np.array(STOCK_CORNER, dtype=np.float64)
    return lo, lo + np.array(STOCK_SIZE, dtype=np.float64)


def params_for(kind: str, given: dict) -> dict:
    params = dict(DEFAULTS)
    if kind == "ROUGHING":
        params.update(ROUGH_DEFAULTS)
        renamed = {"rough_stepdown": "stepdown", "rough_stepover": "stepover",
                   "rough_stock_to_leave": "stock_to_leave", "rough_ramp_angle": "ramp_angle"}
        params.update({renamed.get(k, k): v for k, v in given.items()})
    else:
        params.update(given)
    return params


def rectangle(x0, y0, x1, y1) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=np.float64)


def demo_relief_toolpaths(verbose: bool = True, window=None):
    """The relief operations' toolpaths, in machining order, as the add-on computes them;
    with window (x0, y0, x1, y1), every operation's boundary is that rectangle instead
    (a quick piece of the job: its toolpaths differ from the whole job's near the edges)."""
    V, T = relief_arrays()
    lo, hi = demo_stock()
    tools = demo_tools()
    footprint_lo = np.maximum(V[:, :2].min(axis=0) - MARGIN, lo[:2])
    footprint_hi = np.minimum(V[:, :2].max(axis=0) + MARGIN, hi[:2])
    box = rectangle(*footprint_lo, *footprint_hi)
    done = []
    for kind, source, tool_name, given in DEMO_OPERATIONS:
        if kind not in RELIEF_KINDS:
            continue
        boundary = [np.array(RELIEF_BOUNDARY, dtype=np.float64)] if kind == "ROUGHING" else [box]
        if window is not None:
            boundary = [rectangle(*window)]
        inputs = OperationInputs(vertices=V, triangles=T, boundary=boundary, stock_min=lo, stock_max=hi,
                                 previous_toolpaths=list(done))
        start, cpu = time.perf_counter(), time.process_time()
        [tp] = operations.compute(kind, inputs, tools[tool_name], params_for(kind, given))
        tp.safe_z = float(hi[2] + SAFE)
        if verbose:
            n = sum(len(p.points) for p in tp.passes)
            print(f"{kind:<9} {tool_name:<15} {len(tp.passes):>5} passes {n:>7} points "
                  f"({time.perf_counter() - start:.1f} s, {time.process_time() - cpu:.1f} s of CPU)", flush=True)
        done.append(tp)
    return V, T, done


def clip_toolpaths(toolpaths, window, reach):
    """The toolpaths cut to the passes' pieces within `reach` of the window (x0, y0, x1, y1)
    in XY: pieces of the window's neighbourhood, each a pass of its own."""
    from intaglio.cam.toolpath import Pass, Toolpath

    x0, y0, x1, y1 = window
    out = []
    for tp in toolpaths:
        passes = []
        for p in tp.passes:
            pts = p.points
            near = ((pts[:, 0] > x0 - reach) & (pts[:, 0] < x1 + reach) & (pts[:, 1] > y0 - reach)
                    & (pts[:, 1] < y1 + reach))
            # keep a point when it or a neighbour is near (moves crossing the window survive)
            keep = near.copy()
            keep[1:] |= near[:-1]
            keep[:-1] |= near[1:]
            idx = np.flatnonzero(keep)
            if len(idx) == 0:
                continue
            runs = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
            passes += [Pass(pts[r]) for r in runs if len(r) >= 1]
        out.append(Toolpath(tp.name, tp.tool, passes, safe_z=tp.safe_z))
    return out


def stock_counts(V, T, toolpaths, lo, hi, resolution, simplify, region=RELIEF_FOOTPRINT, threads=0):
    """Meshes the simulated stock and counts (see the module docstring); returns a dict."""
    import intaglio_native as ig

    from intaglio.cam.simulate import simulate_stock

    start = time.perf_counter()
    stock = simulate_stock(lo, hi, toolpaths, resolution=resolution, threads=threads)
    t_cut = time.perf_counter() - start
    Vm, Tm = stock.mesh(simplify=simplify, threads=threads)
    t_mesh = time.perf_counter() - start - t_cut
    a, b, c = Vm[Tm[:, 0]], Vm[Tm[:, 1]], Vm[Tm[:, 2]]
    n = np.cross(b - a, c - a)
    cen = (a + b + c) / 3
    x0, y0, x1, y1 = region
    over = ((cen[:, 0] > x0) & (cen[:, 0] < x1) & (cen[:, 1] > y0) & (cen[:, 1] < y1)
            & (cen[:, 2] < hi[2] - 0.05) & (cen[:, 2] > lo[2] + 0.05))
    down = over & (n[:, 2] < 0)
    top = ((Vm[:, 0] > x0) & (Vm[:, 0] < x1) & (Vm[:, 1] > y0) & (Vm[:, 1] < y1) & (Vm[:, 2] < hi[2] - 0.05)
           & (Vm[:, 2] > lo[2] + 0.05))
    dev = ig.deviation(Vm[top], ig.Surface(V, T), threads=threads)
    return dict(resolution=resolution, simplify=simplify, vertices=len(Vm), triangles=len(Tm),
                over=int(over.sum()), down=int(down.sum()), down_at=cen[down], top_vertices=int(top.sum()),
                deepest=float(-dev.min()) if len(dev) else 0.0, below_002=int((dev < -0.02).sum()),
                seconds_cut=t_cut, seconds_mesh=t_mesh, mesh=(Vm, Tm))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cache", type=Path, help="pickle the toolpaths here (reused when present)")
    parser.add_argument("--window", type=float, nargs=4, help="only this XY window of the relief (x0 y0 x1 y1)")
    parser.add_argument("--runs", default="0.25:1e-3,0.1:0", help="resolution:simplify pairs, comma-separated")
    parser.add_argument("--save", type=Path, help="folder to save each mesh in (stock-<h>-<simplify>.npz)")
    args = parser.parse_args()
    if args.cache and args.cache.exists():
        V, T, toolpaths = pickle.loads(args.cache.read_bytes())
    else:
        V, T, toolpaths = demo_relief_toolpaths()
        if args.cache:
            args.cache.write_bytes(pickle.dumps((V, T, toolpaths)))
    lo, hi = demo_stock()
    region = RELIEF_FOOTPRINT
    if args.window:
        region = tuple(args.window)
        reach = max(tp.tool.radius for tp in toolpaths) + 1.0
        toolpaths = clip_toolpaths(toolpaths, region, reach)
        lo = np.array([region[0] - reach, region[1] - reach, lo[2]])
        hi = np.array([region[2] + reach, region[3] + reach, hi[2]])
    print(f"demo relief stock {tuple(lo)} - {tuple(hi)}, region {region}")
    for run in args.runs.split(","):
        h, simp = (float(v) for v in run.split(":"))
        r = stock_counts(V, T, toolpaths, lo, hi, h, simp, region)
        print(f"h={h:g} simplify={simp:g}: {r['triangles']} triangles, {r['over']} faces over the relief, "
              f"{r['down']} face down; {r['top_vertices']} top vertices, deepest {r['deepest']:.4f} mm below the "
              f"model, {r['below_002']} more than 0.02 mm below (cut {r['seconds_cut']:.1f} s, mesh "
              f"{r['seconds_mesh']:.1f} s)", flush=True)
        if r["down"]:
            print("  downward faces at", np.round(r["down_at"][:20], 3).tolist())
        if args.save:
            args.save.mkdir(parents=True, exist_ok=True)
            np.savez(args.save / f"stock-{h:g}-{simp:g}.npz", vertices=r["mesh"][0], triangles=r["mesh"][1])


if __name__ == "__main__":
    main()
