"""V-carving of outlines and lettering along the medial axis (bpy-free).

The V-bit (the operation's tool: kind "V", `angle` its included angle) runs
along the medial axis of the outline region, read from its Voronoi diagram
(see native/src/offset/offset.hpp for which diagram edges count as axis), at
z = top - clearance / tan(angle / 2), so its cone touches the outline on both
sides at every point: the carving's walls rise from the axis to the outline
at the bit's own angle and sharp corners stay sharp.

Depth limit: the cut never goes deeper than params["max_depth"] nor than
the depth at which the bit's cone reaches its full diameter
(radius / tan(angle / 2); below that the shank would cut the walls). Where
the axis would go deeper, it stops at the clearance r0 = limit * tan(angle/2)
and the V-bit follows the offset at r0 at the depth limit instead, which
carves the walls of the flat floor exactly. The floor (the region farther
than r0 from the outline) is then cleared at the depth limit:

* with params["floor_tool"] (a cam.tools.Tool, flat end mill): a pocket of
  that tool (offsets r0 + its radius + k * stepover, nested and linked as in
  cam.pocket), a second Toolpath (part "floor", cut before the V-bit's);
* without it: with the V-bit's own tip, at offsets r0 + k * stepover in the
  same toolpath, plus medial-axis passes where the floor narrows between two
  offsets (cam.pocket.axis_cleanup with reach stepover / 2), so every floor
  point is within stepover / 2 of a pass: ridges at most
  stepover / (2 tan(angle / 2)) high remain (pick a small stepover, or a
  floor tool).

Both floors are nested and linked as in cam.pocket (inside out, one branch at
a time, climb or conventional as params["climb"] says (default climb: the
floor's walls counter-clockwise, around islands clockwise, cam.direction), tool kept down for moves within the link radius: the floor tool's
radius, or the stepover for the tip, whose moves stay at least r0 from the
outline so its cone never touches the walls).

The chains are ordered (and reversed where that helps) by the TSP heuristic
of cam.ordering to shorten the rapids.

Depth passes (params["stepdown"] > 0, for hard woods; 0 or a stepdown at
least the whole depth: one pass, the result above bit for bit). The depths
d_k = min(k * stepdown, D) count down from the stock top to the carving's
deepest D. Depth pass k runs the V-bit along the SAME chains as the final
carving, clamped at z = top - d_k (points inserted where a chain crosses
that height), and from the second pass on only the pieces of the chains
deeper than the pass before (the rest is already at its final depth); its
floor, if any, is the final floor region (clearance > r0) cleared at
top - d_k. The rule that keeps every cut within stepdown of the stock the
earlier passes left: every pass follows, point for point, a path the pass
before it ran at most stepdown higher (or the stock top), so the cone (or
the floor tool) removes at most stepdown anywhere below what that earlier
cone left; that holds in any order of the V-bit's and the floor tool's
toolpaths (the floor tool's may run first, as the export writes it).
Clamping at the shallower levels' own offsets (the V-carve with max_depth
d_k) would not: its groove leaves the floor region standing, and the next
level's offset, stepdown further in, cuts up to 2 * stepdown into it unless
that whole region were cleared at every level. Passes below the first
know the material above their start (Pass.entry_top: the height the pass
above ran through there), so the post's entry starts just above it.

Parameters: max_depth, tolerance, stepover (floor), climb (floor), stepdown (optional,
0: one pass), floor_tool (optional Tool), filter_angle (optional, degrees, default 30: axis branches between
outline segments turning by less than this are left out).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from . import ordering
from . import outlines as ol
from .params import MAX_LOOPS, setting, within_budget
from .progress import checkpoint, progress_range
from .pocket import axis_cleanup, check_stepover, order_branches, plan_loops
from .toolpath import FLOOR, Pass, Toolpath, part_name
from .tools import Tool


def depth_limit(tool: Tool, max_depth: float, start_depth: float = 0.0) -> float:
    """The deepest the V-bit carves below its start (the stock top less start_depth): max_depth
    (0: no limit), and never deeper than its cone reaches its full diameter below the stock top."""
    half = math.radians(tool.angle) / 2
    full_cone = tool.radius / math.tan(half) - start_depth
    return min(max_depth, full_cone) if max_depth > 0 else full_cone


def check_tools(tool: Tool, params: dict[str, Any], what: str = "V-carve", floor: str = "the V-carve floor"):
    """The floor tool (or None) after checking both tools; ValueError naming the one that does not fit."""
    if tool.kind != "V":
        raise ValueError(f"{what} needs a V-bit, but tool '{tool.name}' is a {tool.kind} cutter")
    floor_tool = params.get("floor_tool")
    if floor_tool is not None:
        if not isinstance(floor_tool, Tool):
            raise ValueError("parameter 'floor_tool' must be a cam.tools.Tool")
        floor_tool.validate()
        if floor_tool.kind not in ("FLAT", "BULL"):
            raise ValueError(f"{floor} needs a flat or bull end mill, not a {floor_tool.kind} tool")
    return floor_tool


def vcarve_operation(inputs, tool: Tool, params: dict[str, Any], progress=None, cancel=None) -> list[Toolpath]:
    """cam.operations.compute() entry point for the VCARVE kind: carve_region's toolpaths."""
    check_tools(tool, params)
    tolerance = setting(params, "tolerance", 0.01, positive=True)
    max_depth = setting(params, "max_depth", 0.0, minimum=0.0)
    limit = depth_limit(tool, max_depth)
    top = ol.top_z(inputs)
    region = ol.outline_region(inputs, params, progress_range(progress, 0.0, 0.4), cancel, tolerance)
    return carve_region(region, tool, params, top, limit, progress=progress, cancel=cancel)


def carve_region(region, tool: Tool, params: dict[str, Any], top: float, limit: float, start_depth: float = 0.0,
                 name: str = "V-carve", progress=None, cancel=None):
    """The V-carve of an OutlineRegion, its toolpaths in cutting order: the floor tool's floor
    clearing (part cam.toolpath.FLOOR) when params["floor_tool"] gives one, then the V-bit's.

    The carving starts start_depth below `top` (the stock top; the cone's walls reach above
    that start, up to the top) and goes at most `limit` deeper; params["stepdown"] > 0 cuts it
    in depth passes counted from `top` (module docstring). progress: the fraction past 0.4.
    """
    floor_tool = check_tools(tool, params)
    tolerance = setting(params, "tolerance", 0.01, positive=True)
    filter_angle = setting(params, "filter_angle", 30.0, minimum=0.0)
    stepdown = setting(params, "stepdown", 0.0, minimum=0.0)
    start = top - start_depth
    paths, closed, r0 = region.vcarve(tool.angle, limit, tolerance, filter_angle)
    checkpoint(progress, cancel, 0.45, name)
    vbit = Toolpath(name=name, tool=tool)
    chains = []
    for p in paths:
        pts = p.copy()
        pts[:, 2] += start
        chains.append(pts)
    has_floor = math.isfinite(r0) and r0 < region.max_clearance
    deepest = start - limit if has_floor or not chains else min(float(c[:, 2].min()) for c in chains)
    # depth passes down to the carving's deepest point (a prism carving may stop short of the limit)
    levels = ol.depth_levels(top, max(top - deepest, 1e-9), stepdown)
    if len(levels) == 1:
        vbit.passes += _ordered(chains)
    else:
        for k, z in enumerate(levels):
            last = k == len(levels) - 1
            vbit.passes += _level_passes(chains, None if last else z, levels[k - 1] if k else None)
    floor_path = None
    if has_floor:
        checkpoint(progress, cancel, 0.5, name)
        # the floor region is uncut stock: it is cleared at every depth pass (the last one exact)
        passes = _floor_passes(region, r0, floor_tool, params, tolerance, levels[:-1] + [start - limit],
                               progress_range(progress, 0.5, 1.0), cancel)
        if floor_tool is not None:
            floor_path = Toolpath(name=part_name(name, FLOOR), tool=floor_tool, passes=passes, part=FLOOR)
        else:
            vbit.passes.extend(passes)
    return [vbit] if floor_path is None else [floor_path, vbit]


def _ordered(chains, prev_z: float | None = None) -> list[Pass]:
    """The chains as passes in the order (and directions) the TSP heuristic gives. With prev_z
    (a depth pass below the first), each pass knows the material above its start: the pass before
    it ran through the same point at max(its own height, prev_z) (the chains' heights before
    clamping are in `chains`; clamping happens in _level_passes)."""
    if not chains:
        return []
    starts = np.array([c[0, :2] for c in chains])
    ends = np.array([c[-1, :2] for c in chains])
    order, flipped = ordering.order_paths(starts, ends, reversible=True)
    out = []
    for i, f in zip(order, flipped):
        pts = chains[i][::-1] if f else chains[i]
        out.append(Pass(pts.copy(), entry_top=None if prev_z is None else max(float(pts[0, 2]), prev_z)))
    return out


def _level_passes(chains, z: float | None, prev_z: float | None) -> list[Pass]:
    """One depth pass: the chains clamped at z (None: the final depth, unclamped) and, below the
    first pass, only their pieces deeper than prev_z (the rest was cut at its final depth already)."""
    pieces = []
    for c in chains:
        c = _with_crossings(c, z) if z is not None else c
        if prev_z is None:
            pieces.append(c)
        else:
            pieces += _pieces_below(c, prev_z)
    passes = _ordered(pieces, prev_z)
    if z is not None:
        for p in passes:
            p.points[:, 2] = np.maximum(p.points[:, 2], z)
    return passes


def _with_crossings(chain: np.ndarray, z: float) -> np.ndarray:
    """The chain with a point inserted where a segment crosses height z (so that clamping the
    points at z gives exactly the chain cut off at z)."""
    a, b = chain[:-1, 2], chain[1:, 2]
    cross = np.flatnonzero((a - z) * (b - z) < 0)
    if not len(cross):
        return chain
    f = (z - a[cross]) / (b[cross] - a[cross])
    extra = chain[cross] + f[:, None] * (chain[cross + 1] - chain[cross])
    extra[:, 2] = z
    return np.insert(chain, cross + 1, extra, axis=0)


def _pieces_below(chain: np.ndarray, z: float) -> list[np.ndarray]:
    """The runs of the chain deeper than z, each from where it crosses z (closed chains, first
    point repeated, stay closed when wholly below)."""
    eps = 1e-9
    below = chain[:, 2] < z - eps
    if below.all():
        return [chain]
    if not below.any():
        return []
    closed = len(chain) > 2 and np.array_equal(chain[0], chain[-1])
    if closed:  # start at a point that is not below, so no run wraps around the start
        k = int(np.flatnonzero(~below)[0])
        chain = np.vstack([chain[k:-1], chain[:k + 1]])
    chain = _with_crossings(chain, z)
    below = chain[:, 2] < z - eps
    out = []
    idx = np.flatnonzero(below)
    runs = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
    for r in runs:
        lo, hi = max(int(r[0]) - 1, 0), min(int(r[-1]) + 1, len(chain) - 1)
        out.append(chain[lo:hi + 1].copy())
    return out


def _floor_passes(region, r0: float, floor_tool, params, tolerance: float, heights, progress,
                  cancel) -> list[Pass]:
    """The floor's pocket at each of the heights (top down), one branch at a time: the floor
    tool's, or the V-bit tip's (see the module docstring). A branch's first pass below its first
    height starts where that branch's pass above began: the material there is no higher."""
    fradius = floor_tool.radius if floor_tool is not None else 0.0
    stepover = setting(params, "stepover", max(fradius, tolerance * 10), positive=True)
    if floor_tool is not None:
        check_stepover(stepover, floor_tool, "V-carve floor")
    first = r0 + fradius if floor_tool is not None else r0 + stepover
    within_budget("V-carve", (region.max_clearance - first) / stepover, MAX_LOOPS, "floor offset loops",
                  f"a floor stepover of {stepover:g} mm: raise the stepover")
    distances = []
    d = first
    while d < region.max_clearance:
        distances.append(d)
        d = first + len(distances) * stepover
    if not distances:
        return []
    skip = ()
    if floor_tool is None:
        # The V-bit's own pass along the floor's edge (r0) is the first level of the tip's
        # floor pocket: it shapes the tree and the clean-up, and is not cut twice.
        distances = [r0] + distances
    loops, level, comp, parent, _ = region.levels(distances, tolerance)
    if floor_tool is None:
        skip = [i for i in range(len(loops)) if level[i] == 0]
    reach = fradius if floor_tool is not None else 0.5 * stepover
    extra = axis_cleanup(region, distances, loops, level, comp, reach, tolerance,
                         progress=progress_range(progress, 0.1, 0.8), cancel=cancel)
    checkpoint(progress, cancel, 0.8, "the V-carve floor")
    link_radius = fradius if floor_tool is not None else stepover * (1 + 1e-6)
    passes = []
    climb = bool(params.get("climb", True))
    for branch in order_branches(plan_loops(loops, level, comp, parent, link_radius, climb=climb,
                                            extra=extra, skip=skip)):
        for k, z in enumerate(heights):
            for j, (pts, linked) in enumerate(branch):
                above = heights[k - 1] if k and j == 0 else None
                passes.append(Pass(ol.with_z(pts, z), linked=linked and j > 0, entry_top=above))
    return passes

