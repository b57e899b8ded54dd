"""V-carve of a 200-character paragraph set in a connected script font, whose letters
overlap their neighbours, against the same text in a font whose letters do not overlap
(issue 18).

The outlines come from Blender text objects (bpy, a millimetre scene, 5 mm letters) through
scene.outlines, as Compute reads them. Times, best of 3, in one run:
  * the outline clean-up alone: cam.fill.filled_loops (the nonzero union with GEOS),
  * the whole cam V-carve operation, clean-up included (cam.operations.compute),
and the clean-up's share of the rest of the V-carve. Target: the clean-up adds less than 30%.

Run: PYTHONPATH=build/pyengine:build/pkgroot .venv/bin/python bench/bench_vcarve_script.py
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "fixtures"))
pkg_root = ROOT / "build" / "pkgroot"
pkg_root.mkdir(parents=True, exist_ok=True)
if not (pkg_root / "intaglio").exists():
    (pkg_root / "intaglio").symlink_to(ROOT, target_is_directory=True)
sys.path.insert(0, str(pkg_root))

import bpy  # noqa: E402
import lettering  # noqa: E402
from intaglio.cam import fill, operations  # noqa: E402
from intaglio.cam.operations import OperationInputs  # noqa: E402
from intaglio.cam.tools import Tool  # noqa: E402
from intaglio.scene import outlines  # noqa: E402

FONTS = {
    "script (Dancing Script, letters joined)": "/usr/share/fonts/opentype/dancingscript/DancingScript-Regular.otf",
    "plain (Free Sans, no overlaps)": "/usr/share/fonts/truetype/freefont/FreeSans.ttf",
}


def best_of(fn, repeat=3):
    best, out = math.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def paragraph_outlines(text: str, font_path: str):
    """The text's loops and their sources, as Compute reads them (5 mm letters, mm scene)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.unit_settings.scale_length = 0.001
    curve = bpy.data.curves.new("Paragraph", "FONT")
    curve.body = text
    curve.size = 5.0
    curve.font = bpy.data.fonts.load(font_path)
    obj = bpy.data.objects.new("Paragraph", curve)
    scene.collection.objects.link(obj)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    return outlines.outline_loops_and_sources([obj], depsgraph, scene, tolerance=0.01, with_z=True)


def main() -> None:
    text, _ = lettering.load("bench")
    print(f"paragraph: {len(text.replace(chr(10), ''))} characters")
    tool = Tool(name="V60", kind="V", diameter=6.0, angle=60.0)
    params = dict(max_depth=1.0, tolerance=0.01, stepover=0.05)
    for label, path in FONTS.items():
        if not Path(path).exists():
            print(f"{label}: {path} is missing (make debian-packages installs it)")
            continue
        loops, sources = paragraph_outlines(text, path)
        t_fill, filled = best_of(lambda: fill.filled_loops(loops, sources))
        united = sum(len(s) > 1 for s in filled.sources)
        inputs = OperationInputs(loops=loops, loop_sources=sources)
        t_op, tp = best_of(lambda: operations.compute("VCARVE", inputs, tool, params)[-1])
        share = t_fill / max(t_op - t_fill, 1e-9)
        print(f"{label}: {len(loops)} loops -> {len(filled.loops)} ({united} united from several), "
              f"{sum(map(len, loops))} points")
        print(f"  clean-up (cam.fill):          {t_fill:.3f} s")
        print(f"  V-carve, clean-up included:   {t_op:.3f} s ({len(tp.passes)} passes)")
        print(f"  clean-up adds {100 * share:.1f}% to the rest of the V-carve "
              f"-> {'under' if share < 0.30 else 'OVER'} the 30% target")


if __name__ == "__main__":
    main()
