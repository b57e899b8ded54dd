"""Rough + finish against a layered raster-only job on the demo relief (issue 13).

Both jobs carve the demo's relief (examples/demo.py relief_arrays: 100 x 80 mm,
8 mm deep) out of a 12 mm slab and obey the same rule: no move cuts deeper into
uncut stock than its stepdown.

- rough + finish: 3D roughing with a 6 mm flat end mill (2 mm levels, 2.4 mm
  stepover, 0.5 mm stock to leave, F1500), then the 3 mm ball-nose raster
  finish (0.6 mm stepover, F1200) in layers against the stock the roughing left
  (max depth of cut = the ball's diameter: one layer where the roughing left
  little);
- raster only: the same ball-nose raster, in layers from the slab's top (each
  at most 3 mm deeper than the stock the layers above left).

Prints, per job, the compute time, the G-code's estimated machining time (feed
moves at their feeds plus rapids at the stated rapid rate; acceleration not
counted) and the ratio raster-only / rough + finish (above 1: roughing saves
machine time).

Run: PYTHONPATH=build/pyengine:build/pkgroot python bench/bench_relief_job.py [--rapid 5000]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "examples"))

from demo import relief_arrays  # noqa: E402

from intaglio.cam import gcode, operations  # noqa: E402
from intaglio.cam.operations import OperationInputs  # noqa: E402
from intaglio.cam.tools import Tool  # noqa: E402

FLAT6 = Tool(name="Flat 6 mm", kind="FLAT", number=1, diameter=6.0, feed=1500.0, plunge_feed=400.0)
BALL3 = Tool(name="Ball 3 mm", kind="BALL", number=2, diameter=3.0, corner_radius=1.5, feed=1200.0)
FINISH = dict(stepover=0.6, sampling=0.3, tolerance=0.01)
ROUGH = dict(stepdown=2.0, stepover=2.4, stock_to_leave=0.5, sampling=0.5, tolerance=0.01)


def inputs_for(vertices, triangles, previous=()):
    box = [np.array([-3.0, -3.0]), np.array([103.0, -3.0]), np.array([103.0, 83.0]), np.array([-3.0, 83.0])]
    return OperationInputs(vertices=vertices, triangles=triangles, boundary=[np.array(box)],
                           stock_min=np.array([-6.0, -6.0, -12.0]), stock_max=np.array([106.0, 86.0, 0.0]),
                           previous_toolpaths=list(previous))


def timed(kind, inputs, tool, params):
    start = time.perf_counter()
    [toolpath] = operations.compute(kind, inputs, tool, dict(params))
    return toolpath, time.perf_counter() - start


def machining(toolpaths, rapid_rate):
    settings = gcode.JobSettings(clearance_z=15.0, entry=gcode.RAMP, ramp_angle=5.0, ramp_height=3.0,
                                 rapid_rate=rapid_rate)
    return gcode.build_program(toolpaths, settings)[1]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rapid", type=float, default=5000.0, help="rapid rate for the estimate (mm/min)")
    args = parser.parse_args()
    V, T = relief_arrays()
    rough, t_rough = timed("ROUGHING", inputs_for(V, T), FLAT6, ROUGH)
    finish, t_finish = timed("RASTER", inputs_for(V, T, [rough]), BALL3, FINISH)
    only, t_only = timed("RASTER", inputs_for(V, T), BALL3, FINISH)
    both = machining([rough, finish], args.rapid)
    alone = machining([only], args.rapid)
    print(f"demo relief 100 x 80 x 8 mm from a 12 mm slab; rapids at {args.rapid:g} mm/min")
    print(f"{'job':<34}{'compute s':>10}{'feed m':>9}{'feed min':>10}{'rapid min':>10}{'total':>14}")
    for label, info, secs in (("rough + finish (6 flat, 3 ball)", both, t_rough + t_finish),
                              ("raster only, layered (3 ball)", alone, t_only)):
        print(f"{label:<34}{secs:>10.1f}{info.feed_length / 1000:>9.1f}{info.feed_time:>10.1f}"
              f"{info.rapid_time:>10.1f}{gcode.format_minutes(info.machining_time):>14}")
    print(f"raster-only / rough + finish machining time: {alone.machining_time / both.machining_time:.2f}x")


if __name__ == "__main__":
    main()
