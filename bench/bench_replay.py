"""Speed of the independent G-code replay (tests/fixtures/gcode_replay.py) on a
demo-sized job: a 100 x 80 x 12 mm stock, written by cam.gcode for LinuxCNC:

1. roughing with a 6 mm flat end mill: zig-zag levels 2 mm apart down to the
   relief plus 0.5 mm, 2.4 mm stepover (ramped entry);
2. finishing with a 3 mm ball nose: a linked zig-zag raster over the relief,
   0.4 mm stepover, points every 0.25 mm;
3. a pocket with a 2 mm flat: circles (arcs) around a boss.

Prints the move count, the replay time at 0.2 mm cells, and the findings.
Run: python bench/bench_replay.py [--cell 0.2]
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "fixtures"))

import gcode_replay as gr  # noqa: E402

from cam.gcode import RAMP, JobSettings, build_program  # noqa: E402
from cam.toolpath import Pass, Toolpath  # noqa: E402
from cam.tools import Tool  # noqa: E402

STOCK = ((0.0, 0.0, -12.0), (100.0, 80.0, 0.0))


def relief(x, y):
    """Heights below the stock top: a wavy dome, -10 at the edges."""
    return -10.0 + 8.0 * np.exp(-((x - 50) ** 2 + (y - 40) ** 2) / 900.0) + 0.6 * np.sin(x / 4.0) * np.cos(y / 5.0)


def job():
    flat = Tool(name="flat 6", kind="FLAT", number=1, diameter=6.0, feed=1500.0, plunge_feed=400.0)
    ball = Tool(name="ball 3", kind="BALL", number=2, diameter=3.0, feed=1200.0, plunge_feed=300.0)
    small = Tool(name="flat 2", kind="FLAT", number=3, diameter=2.0, feed=800.0, plunge_feed=200.0)
    rough = []
    x = np.linspace(-3.5, 103.5, 429)
    for z in (-2.0, -4.0, -6.0, -8.0, -9.5):
        for k, y in enumerate(np.arange(0.0, 80.01, 2.4)):
            xs = x if k % 2 == 0 else x[::-1]
            # stay 0.5 mm + the cutter radius's worth above the relief (crude: the max around)
            floor = relief(xs, np.full_like(xs, y)) + 1.5
            zz = np.maximum(floor, z)
            rough.append(Pass(np.column_stack([xs, np.full_like(xs, y), zz]), linked=k > 0))
    finish = []
    xf = np.linspace(0.0, 100.0, 401)
    for k, y in enumerate(np.arange(0.0, 80.01, 0.4)):
        xs = xf if k % 2 == 0 else xf[::-1]
        finish.append(Pass(np.column_stack([xs, np.full_like(xs, y), relief(xs, np.full_like(xs, y))]),
                           linked=k > 0))
    a = np.linspace(0, 2 * math.pi, 361)
    pocket = [Pass(np.column_stack([85 + r * np.cos(a), 15 + r * np.sin(a), np.full_like(a, -10.5)]), linked=i > 0)
              for i, r in enumerate(np.arange(3.0, 9.01, 1.5))]
    return [Toolpath("Roughing", flat, rough, safe_z=3.0, kind="ROUGH"),
            Toolpath("Finish", ball, finish, safe_z=3.0, kind="RASTER"),
            Toolpath("Pocket", small, pocket, safe_z=3.0, kind="POCKET")], {1: flat, 2: ball, 3: small}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cell", type=float, default=0.2)
    args = ap.parse_args()
    tps, tools = job()
    text, info = build_program(tps, JobSettings(entry=RAMP, clearance_z=10.0))
    t0 = time.perf_counter()
    rep = gr.check_program(text, tools, *STOCK, cell=args.cell, stepdowns={"Roughing": 2.0, "Finish": 2.0})
    dt = time.perf_counter() - t0
    print(f"{len(rep.code)} moves ({info.line_moves} lines, {info.arc_moves} arcs, {info.rapid_moves} rapids), "
          f"{rep.heightmap.top.size} cells of {rep.heightmap.dx:.3f} mm: replay {dt:.1f} s")
    print(rep.summary(show=3))
    print(f"machining time at 5000 mm/min rapids: {rep.machining_time(5000.0):.1f} min")


if __name__ == "__main__":
    main()
