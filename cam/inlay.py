"""V-carve inlays: the female pocket and the male plug of the same outlines (bpy-free).

Vectric's inlay workflow, with the same V-bit (included angle 2 * theta,
t = tan(theta)) for both parts. c(q) is the distance from a point q to the
outlines, positive inside the design (the outlines' region), heights below
count from the stock top of each part (the outlines' own plane, top_z).

Pocket (INLAY_POCKET, cut in the base board): the V-carve of the design
with params["pocket_depth"] F as its flat depth (0: the cone's full depth),
exactly a VCARVE with max_depth F: its surface is -min(c / t, F) inside the
design.

Plug (INLAY_PLUG, cut in a second board of the same thickness above the
outlines' plane, set up at the same program zero): the V-carve of the
design's complement (a rectangle params["plug_margin"] beyond the design's
bounding box, minus the design), mirrored left to right about the vertical
line x = x_c through the centre of the outlines' bounding box (as drawn),
so the plug lies over the same area and reads right once turned over about
that line. Its carving starts params["plug_start_depth"] S below the plug's
top and goes params["plug_flat_depth"] F_m deeper (its cleared floor, the
plug's backing); the cone's walls reach up into the design: its surface is
min(0, max(-S - F_m, -S + c / t)) (in the mirrored frame).

The fit. Turned over and pressed in until its walls are the glue gap
params["glue_gap"] g (measured square to the walls) from the pocket's,
the plug's face (its uncut top) hangs at h = g / sin(theta) - S above the
pocket's top, so the plug's surface is h + S - c / t over the walls: the
pocket's walls moved out by g. The pocket's surface offset outward by g is,
over the design where c >= g cos(theta) (away from the rounded offset of
the pocket's rim), max(g - F, g / sin(theta) - c / t): the plug's surface
there exactly when S = S* = F + g (1 / sin(theta) - 1), the automatic start
depth (params["plug_start_depth"] = 0): the plug's face then lies g above
the pocket's floor. A smaller S leaves a wider gap at the floor
(F + h, fit().floor_gap); a larger one is refused (the plug would bottom out
before its walls are g from the pocket's). Over the rest of the board the
plug stays farther than g: its backing and walls beyond the design hang
g / sin(theta) + F_m or more above the pocket's top (fit().board_gap, the
saw gap). The plug board must not reach beyond the boundary rectangle: there
it is uncut and would meet the base board before the plug seats.

Both parts take VCARVE's parameters: tolerance, stepover, climb, stepdown
(depth passes, counted from each part's top), filter_angle, and the plug
floor_tool (optional flat end mill for the plug's backing); each returns its
toolpaths in cutting order as VCARVE does: the floor tool's (the plug's, if it
has one) and then the V-bit's.

The pocket refuses a floor tool: one of radius R leaves the inside corners of
the pocket's floor beyond its reach at the V-bit's walls (VCARVE's floor does
the same), and there the plug's face corners would come closer than the glue
gap (on a square pocket with a 1 mm end mill, by more than 0.05 mm within
(depth t + R) * sqrt(2) of the corners): the plug would bottom out before it
seats. The V-bit tip clears the pocket's floor instead, with no such corners.

Limits. The fit is as exact as the two carvings: the toolpaths' chord
tolerance, the axis branches VCARVE's filter_angle leaves out (sampled
curves), and the ridges stepover / (2 t) high the V-bit tip's floor leaves
between its passes (pick a small stepover for the pocket).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import outlines as ol
from .loops2d import xy_loops
from .params import setting
from .progress import progress_range
from .toolpath import Toolpath
from .tools import Tool
from .vcarve import carve_region, check_tools, depth_limit


@dataclass(frozen=True)
class InlayFit:
    """The pair's depths and how the plug sits in the pocket (mm; heights above the pocket's top)."""

    pocket_depth: float  # the pocket's deepest, below its top (its flat depth, within the cone's reach)
    start_depth: float   # S: where the plug's V-carve starts below the plug's top
    plug_depth: float    # how far the plug's carving goes below S (its backing)
    glue_gap: float      # g, square to the walls
    seat: float          # h: height of the plug's face once pressed in (negative: inside the pocket)
    floor_gap: float     # from the pocket's floor up to the plug's face
    board_gap: float     # from the pocket's top up to the plug's backing (the saw gap)


def fit(tool: Tool, params: dict[str, Any]) -> InlayFit:
    """The pair's depths from the parameters; ValueError naming the one that cannot work."""
    check_tools(tool, params, "an inlay", "an inlay's floor")
    half = math.radians(tool.angle) / 2
    gap = setting(params, "glue_gap", 0.1, minimum=0.0)
    pocket = depth_limit(tool, setting(params, "pocket_depth", 3.0, minimum=0.0))
    auto = pocket + gap * (1 / math.sin(half) - 1)
    start = setting(params, "plug_start_depth", 0.0, minimum=0.0) or auto
    if start > auto * (1 + 1e-9):
        raise ValueError(f"the plug's start depth {start:g} mm is deeper than {auto:.4g} mm, where the plug's face "
                         f"meets the pocket's floor at the {gap:g} mm glue gap: the plug would bottom out before "
                         "its walls fit (use 0 for that start depth, or less)")
    plug = depth_limit(tool, setting(params, "plug_flat_depth", 1.0, positive=True), start)
    if plug <= 0:
        raise ValueError(f"the plug's start depth {start:g} mm is deeper than the cone of tool '{tool.name}' "
                         f"reaches ({tool.radius / math.tan(half):g} mm): use a wider V-bit or a shallower pocket")
    seat = gap / math.sin(half) - start
    return InlayFit(pocket, start, plug, gap, seat, pocket + seat, seat + start + plug)


def mirror_axis(loops) -> float:
    """x_c: the vertical line the plug is mirrored about (the centre of the outlines' bounding box)."""
    xs = np.concatenate([np.asarray(L, dtype=np.float64)[:, 0] for L in xy_loops(loops)])
    return 0.5 * (float(xs.min()) + float(xs.max()))


def mirror(points: np.ndarray, x_c: float) -> np.ndarray:
    """Points mirrored left to right about x = x_c (their loops' orientation reverses)."""
    out = np.array(points, dtype=np.float64)
    out[:, 0] = 2 * x_c - out[:, 0]
    return out


def plug_loops(region, x_c: float, margin: float) -> list[np.ndarray]:
    """The plug's outlines: a counter-clockwise rectangle `margin` beyond the design's bounding box
    and the design's prepared loops mirrored about x_c (mirroring makes the design's outer loops
    clockwise and its holes counter-clockwise: the same complement by the even-odd and the
    nonzero rule)."""
    design = [mirror(L, x_c) for L in region.loops]
    pts = np.concatenate(design)
    (x0, y0), (x1, y1) = pts.min(axis=0) - margin, pts.max(axis=0) + margin
    return [np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])] + design


def inlay_pocket_operation(inputs, tool: Tool, params: dict[str, Any], progress=None, cancel=None) -> list[Toolpath]:
    """The female pocket (module docstring): only params["pocket_depth"] of the pair's settings shapes it."""
    check_tools(tool, params, "an inlay", "an inlay's floor")
    floor_tool = params.get("floor_tool")
    if floor_tool is not None:
        raise ValueError(f"an inlay pocket is cleared with its V-bit: floor tool '{floor_tool.name}' cannot reach "
                         "the floor's inside corners, where the plug would bottom out before it seats (leave the "
                         "pocket's Floor Tool empty; the plug may have one)")
    depth = depth_limit(tool, setting(params, "pocket_depth", 3.0, minimum=0.0))
    tolerance = setting(params, "tolerance", 0.01, positive=True)
    region = ol.outline_region(inputs, params, progress_range(progress, 0.0, 0.4), cancel, tolerance)
    return carve_region(region, tool, params, ol.top_z(inputs), depth, 0.0, "Inlay pocket", progress, cancel)


def inlay_plug_operation(inputs, tool: Tool, params: dict[str, Any], progress=None, cancel=None) -> list[Toolpath]:
    """The male plug, mirrored about mirror_axis(inputs.loops) (module docstring)."""
    f = fit(tool, params)
    tolerance = setting(params, "tolerance", 0.01, positive=True)
    wall = f.plug_depth * math.tan(math.radians(tool.angle) / 2)
    margin = setting(params, "plug_margin", 0.0, minimum=0.0) or 2 * wall + 1.0
    design = ol.outline_region(inputs, params, progress_range(progress, 0.0, 0.2), cancel, tolerance)
    loops = plug_loops(design, mirror_axis(inputs.loops), margin)
    region = ol.region(loops, progress_range(progress, 0.2, 0.4), cancel, tolerance)
    return carve_region(region, tool, params, ol.top_z(inputs), f.plug_depth, f.start_depth, "Inlay plug", progress,
                        cancel)
