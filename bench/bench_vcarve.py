"""V-carve of a 200-character paragraph in Blender's font (tests/fixtures/lettering.npz).

Times, in one run:
  * intaglio_native.OutlineRegion (outline preparation + Voronoi diagram),
  * the V-carve paths from it, and the whole cam.vcarve operation (engine + chain ordering),
  * the peer: boost.polygon's Voronoi diagram of the same segments through pyvoronoi
    (construction only, no medial-axis extraction), for the ratio of diagram times;
  * a 40 mm circle drawn as a poly curve of 30,000 and 100,000 points (float32, as
    Blender stores them) through the whole operation: the targets of issue 17 are 5 s
    and 15 s (it once did not finish in 120 s).

Run: PYTHONPATH=<engine build dir> python bench/bench_vcarve.py
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "fixtures"))
pkg_root = ROOT / "build" / "pkgroot"
pkg_root.mkdir(parents=True, exist_ok=True)
if not (pkg_root / "intaglio").exists():
    (pkg_root / "intaglio").symlink_to(ROOT, target_is_directory=True)
sys.path.insert(0, str(pkg_root))

import intaglio_native  # noqa: E402
import lettering  # noqa: E402
from intaglio.cam import operations  # noqa: E402
from intaglio.cam.operations import OperationInputs  # noqa: E402
from intaglio.cam.tools import Tool  # noqa: E402


def best_of(fn, repeat=3):
    best, out = math.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    text, loops = lettering.load("bench")
    chars = len(text.replace("\n", ""))
    nseg = sum(len(L) for L in loops)
    print(f"paragraph: {chars} characters, {len(loops)} loops, {nseg} segments")

    t_region, region = best_of(lambda: intaglio_native.OutlineRegion(loops))
    t_paths, (paths, closed, r0) = best_of(lambda: region.vcarve(60.0, 1.0, 0.01))
    tool = Tool(name="V60", kind="V", diameter=6.0, angle=60.0)
    inputs = OperationInputs(loops=loops, stock_min=np.array([0.0, -50, -5]), stock_max=np.array([200.0, 10, 0]))
    params = dict(max_depth=1.0, tolerance=0.01, stepover=0.05)
    t_op, tp = best_of(lambda: operations.compute("VCARVE", inputs, tool, params)[-1])
    print(f"intaglio OutlineRegion (clean + Voronoi): {t_region:.3f} s")
    print(f"intaglio vcarve paths:                    {t_paths:.3f} s ({len(paths)} chains, "
          f"{sum(len(p) for p in paths)} points)")
    print(f"cam V-carve operation (all, ordered):     {t_op:.3f} s ({len(tp.passes)} passes) "
          f"-> {'under' if t_op < 2.0 else 'OVER'} the 2 s target")

    dense_circles(tool)

    try:
        import pyvoronoi
    except ImportError:
        print("pyvoronoi not installed: no peer ratio")
        return

    def peer():
        pv = pyvoronoi.Pyvoronoi(10000)  # integer grid of 0.1 um
        for L in loops:
            for a, b in zip(L, np.roll(L, -1, axis=0)):
                pv.AddSegment([[float(a[0]), float(a[1])], [float(b[0]), float(b[1])]])
        pv.Construct()
        return pv.CountEdges()

    t_peer, edges = best_of(peer)
    print(f"peer pyvoronoi (boost.polygon) diagram:   {t_peer:.3f} s ({edges} edges)")
    print(f"ratio intaglio diagram / boost diagram:   {t_region / t_peer:.2f}")


def dense_circles(tool) -> None:
    params = dict(max_depth=3.0, tolerance=0.01, stepover=0.5)
    for n, target in ((30_000, 5.0), (100_000, 15.0)):
        t = np.arange(n) * (2 * np.pi / n)
        circle = np.stack([20 * np.cos(t), 20 * np.sin(t)], axis=1).astype(np.float32).astype(np.float64)
        inputs = OperationInputs(loops=[circle])
        t_op, tp = best_of(lambda: operations.compute("VCARVE", inputs, tool, params)[-1], repeat=1)
        print(f"V-carve of a {n:,}-point circle:      {t_op:.3f} s ({len(tp.passes)} passes) "
              f"-> {'under' if t_op < target else 'OVER'} the {target:g} s target")


if __name__ == "__main__":
    main()
