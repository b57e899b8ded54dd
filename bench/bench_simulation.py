"""Stock-removal simulation speed: the engine's distance field against chunked
manifold3d booleans, and two full-size finishing jobs.

1. A 2,000-move ball-nose finishing raster over a 30 x 30 x 10 mm block:
   cam.simulate.simulate_exact (manifold3d: one convex hull per move, unions
   of 50 sweeps subtracted at a time, as_original + simplify after each step;
   cutter polyhedron of 48 segments) against cam.simulate.simulate_fast
   (intaglio_native.Stock at 0.1 mm: field set-up, cut and dual contouring).
   Prints both times, the ratio exact / fast (target: at least 3) and both
   removed volumes.
2. 100,000 moves (200 raster lines x 500 points, 6 mm ball) on a
   100 x 100 x 20 mm block at 0.1 mm on 2 threads: times of the cut and of
   the mesh (plain and simplified at 1e-3), triangle counts, and peak memory
   (the process's maxrss, which includes the engine's C++ memory, and the
   stock's own estimate of its field). Target: cut + mesh under 30 s.
3. The full-size job: a 1,000,000-move finishing raster (1000 linked lines
   of 1001 points, 0.2 mm apart both ways, 3 mm ball: the demo's finishing
   tool) over a smooth relief on a 200 x 200 x 20 mm block at 0.1 mm on 2
   threads. Times of the field set-up, the cut and the mesh (plain and
   simplified at 1e-3), triangle counts, peak memory (maxrss and the stock's
   own estimate). Targets: set-up + cut + plain mesh under 60 s, peak RSS
   under 6 GB; prints whether they are met. Then the ratio against
   manifold3d on a shared subset: the same raster's points over a 10 x 10 mm
   corner of the block (50 lines of 51 points, about 2,500 moves), through
   cam.simulate.simulate_exact and simulate_fast on that sub-box (each side
   timed over its own work only: set-up, cut, mesh / booleans, mesh out).
   --quick runs 100 of the 1000 lines (a 200 x 20 mm strip of the job: 100,000
   moves) and skips the manifold3d subset.
Run: PYTHONPATH=build/pyengine:build/pkgroot python bench/bench_simulation.py
     [--quick] [--part1 | --part2 | --part3]
"""
from __future__ import annotations

import os
import resource
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import intaglio_native as ig  # noqa: E402

from cam.simulate import simulate_exact, simulate_fast  # noqa: E402
from cam.toolpath import Pass, Toolpath  # noqa: E402
from cam.tools import Tool  # noqa: E402

THREADS = 2


def relief(x, y):
    return 7.0 + 1.5 * np.sin(x / 4.0) * np.cos(y / 5.0)


def raster_job(lines: int, per_line: int, size: float, surface, tool: Tool, safe_z: float) -> Toolpath:
    """Zig-zag raster finishing: `lines` linked passes of `per_line` points on the surface."""
    passes = []
    for k, y in enumerate(np.linspace(0.0, size, lines)):
        x = np.linspace(0.0, size, per_line)
        if k % 2:
            x = x[::-1]
        pts = np.column_stack([x, np.full_like(x, y), surface(x, np.full_like(x, y))])
        passes.append(Pass(pts, linked=k > 0))
    return Toolpath("raster", tool, passes, safe_z=safe_z)


def volume(V, T):
    a, b, c = V[T[:, 0]], V[T[:, 1]], V[T[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def timed_meshes(stock) -> tuple[float, float, int, float, int]:
    """(wall s, CPU s, triangles) of the plain mesh, then (wall s, triangles) simplified at 1e-3."""
    t0, c0 = time.perf_counter(), time.process_time()
    V, T = stock.mesh(threads=THREADS)
    t_mesh, c_mesh = time.perf_counter() - t0, time.process_time() - c0
    n_plain = len(T)
    del V, T
    t0 = time.perf_counter()
    n_simp = len(stock.mesh(simplify=1e-3, threads=THREADS)[1])
    return t_mesh, c_mesh, n_plain, time.perf_counter() - t0, n_simp


def peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def part1() -> None:
    tool = Tool(name="ball 4", kind="BALL", diameter=4.0, flute_length=20.0)
    job = raster_job(20, 101, 30.0, relief, tool, safe_z=12.0)  # 20 x 100 feed moves + 19 links
    moves = job.point_count - 1
    lo, hi = (0.0, 0.0, 0.0), (30.0, 30.0, 10.0)
    t0 = time.perf_counter()
    Vf, Tf = simulate_fast(lo, hi, [job], resolution=0.1, threads=THREADS)
    t_fast = time.perf_counter() - t0
    t0 = time.perf_counter()
    Ve, Te = simulate_exact(lo, hi, [job], segments=48, batch=50)
    t_exact = time.perf_counter() - t0
    box = 30 * 30 * 10
    print(f"1. finishing raster, {moves} feed moves (2,000 along the rows, 19 linking them), 30 x 30 x 10 mm, 4 mm ball")
    print(f"   manifold3d booleans (48 segments, 50 sweeps a step): {t_exact:8.2f} s, "
          f"removed {box - volume(Ve, Te):9.3f} mm^3, {len(Te)} triangles")
    print(f"   intaglio_native.Stock (0.1 mm, cut + mesh):          {t_fast:8.2f} s, "
          f"removed {box - volume(Vf, Tf):9.3f} mm^3, {len(Tf)} triangles")
    print(f"   ratio exact / fast: {t_exact / t_fast:.1f}  (target >= 3)")


def part2(quick: bool) -> None:
    lines = 40 if quick else 200
    size, per = 100.0, 500
    cutter = ig.BallCutter(6.0, 25.0)

    def surface(x, y):
        return 15.0 + 2.5 * np.sin(x / 8.0) * np.cos(y / 10.0) + 0.8 * np.sin(0.3 * x + 0.2 * y)

    path = []
    for k, y in enumerate(np.linspace(0.0, size, 200)[:lines]):
        x = np.linspace(0.0, size, per)
        if k % 2:
            x = x[::-1]
        path.append(np.column_stack([x, np.full_like(x, y), surface(x, y)]))
    path = np.concatenate(path)
    t0 = time.perf_counter()
    stock = ig.Stock((0.0, 0.0, 0.0), (size, size, 20.0), 0.1)
    t_setup = time.perf_counter() - t0
    t0, c0 = time.perf_counter(), time.process_time()
    stock.cut(cutter, path, threads=THREADS)
    t_cut, c_cut = time.perf_counter() - t0, time.process_time() - c0
    t_mesh, c_mesh, n_plain, t_simp, n_simp = timed_meshes(stock)
    total = t_setup + t_cut + t_mesh
    print(f"2. {len(path) - 1} moves, 100 x 100 x 20 mm at 0.1 mm, 6 mm ball, {THREADS} threads"
          + (" (quick: 40 lines)" if quick else ""))
    print(f"   set-up {t_setup:.2f} s, cut {t_cut:.2f} s, mesh {t_mesh:.2f} s ({n_plain} triangles), "
          f"total {total:.2f} s (target < 30 s)")
    print(f"   CPU time (all threads): cut {c_cut:.2f} s, mesh {c_mesh:.2f} s; machine load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores (other work stretches the wall times)")
    print(f"   simplified mesh (1e-3): {t_simp:.2f} s, {n_simp} triangles")
    print(f"   field: {stock.stored_brick_count} stored bricks, ~{stock.memory_bytes / 2**20:.0f} MiB; "
          f"peak RSS {peak_mb():.0f} MiB")


def relief3(x, y):
    """The part-3 relief: tip heights 11.7..18.3 mm on the 20 mm block (part 2's range)."""
    return 15.0 + 2.5 * np.sin(x / 12.0) * np.cos(y / 15.0) + 0.8 * np.sin(0.11 * x + 0.07 * y)


def part3(quick: bool) -> None:
    size, lines_all, per = 200.0, 1000, 1001
    lines = 100 if quick else lines_all
    tool = Tool(name="ball 3", kind="BALL", diameter=3.0, flute_length=20.0)
    cutter = ig.BallCutter(3.0, 20.0)
    ys = np.linspace(0.0, size, lines_all)[:lines]
    xs = np.linspace(0.0, size, per)
    path = []
    for k, y in enumerate(ys):
        x = xs[::-1] if k % 2 else xs
        path.append(np.column_stack([x, np.full_like(x, y), relief3(x, y)]))
    path = np.ascontiguousarray(np.concatenate(path))
    moves = len(path) - 1
    t0 = time.perf_counter()
    stock = ig.Stock((0.0, 0.0, 0.0), (size, size, 20.0), 0.1)
    t_setup = time.perf_counter() - t0
    t0, c0 = time.perf_counter(), time.process_time()
    stock.cut(cutter, path, threads=THREADS)
    t_cut, c_cut = time.perf_counter() - t0, time.process_time() - c0
    del path
    field_mb = stock.memory_bytes / 2**20
    bricks = stock.stored_brick_count
    t_mesh, c_mesh, n_plain, t_simp, n_simp = timed_meshes(stock)
    del stock
    total = t_setup + t_cut + t_mesh
    peak = peak_mb()
    print(f"3. {moves} moves, {lines} raster lines of {per} points over a relief on 200 x 200 x 20 mm at 0.1 mm, "
          f"3 mm ball, {THREADS} threads" + (" (quick: 100 of the 1000 lines)" if quick else ""))
    print(f"   set-up {t_setup:.2f} s, cut {t_cut:.2f} s, mesh {t_mesh:.2f} s ({n_plain} triangles), "
          f"total {total:.2f} s")
    print(f"   CPU time (all threads): cut {c_cut:.2f} s, mesh {c_mesh:.2f} s; machine load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores (other work stretches the wall times)")
    print(f"   simplified mesh (1e-3): {t_simp:.2f} s, {n_simp} triangles")
    print(f"   field: {bricks} stored bricks, ~{field_mb:.0f} MiB; peak RSS {peak:.0f} MiB")
    if not quick:
        print(f"   target set-up + cut + mesh < 60 s: {'met' if total < 60 else 'NOT met'} ({total:.1f} s); "
              f"peak RSS < 6 GB: {'met' if peak < 6 * 1024 else 'NOT met'} ({peak / 1024:.2f} GiB)")
    if quick:
        return
    # the shared subset: the same raster's points over the block's 10 x 10 mm corner
    sub = 10.0
    ys_sub = ys[ys <= sub + 1e-9]
    xs_sub = xs[xs <= sub + 1e-9]
    passes = []
    for k, y in enumerate(ys_sub):
        x = xs_sub[::-1] if k % 2 else xs_sub
        passes.append(Pass(np.column_stack([x, np.full_like(x, y), relief3(x, y)]), linked=k > 0))
    job = Toolpath("raster", tool, passes, safe_z=22.0)
    lo, hi = (0.0, 0.0, 0.0), (sub, sub, 20.0)
    t0 = time.perf_counter()
    Vf, Tf = simulate_fast(lo, hi, [job], resolution=0.1, threads=THREADS)
    t_fast = time.perf_counter() - t0
    t0 = time.perf_counter()
    Ve, Te = simulate_exact(lo, hi, [job], segments=48, batch=50)
    t_exact = time.perf_counter() - t0
    box = sub * sub * 20.0
    print(f"   shared subset: {job.point_count - 1} moves over the 10 x 10 x 20 mm corner")
    print(f"     manifold3d booleans (48 segments, 50 sweeps a step): {t_exact:8.2f} s, "
          f"removed {box - volume(Ve, Te):9.3f} mm^3")
    print(f"     intaglio_native.Stock (0.1 mm, set-up + cut + mesh): {t_fast:8.2f} s, "
          f"removed {box - volume(Vf, Tf):9.3f} mm^3")
    print(f"     ratio exact / fast: {t_exact / t_fast:.1f}")


if __name__ == "__main__":
    quick = "--quick" in sys.argv
    only = [p for p in ("--part1", "--part2", "--part3") if p in sys.argv]
    if not only or "--part1" in only:
        part1()
    if not only or "--part2" in only:
        part2(quick)
    if not only or "--part3" in only:
        part3(quick)
