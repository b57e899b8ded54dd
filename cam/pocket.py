"""Pocketing: clear the inside of closed outlines with offset loops (bpy-free).

Offsets (exact, from the outline's Voronoi diagram) at distances:

* offset_count = 1: one offset at the tool radius (the finishing pass);
* offset_count = N >= 2: N offsets, the first at the tool radius, the next
  ones `stepover` further in each;
* offset_count = -1: the whole pocket, offsets at the tool radius plus
  k * stepover for as long as any remain.

The loops come with their nesting tree (which loop of the previous level
encloses each region) and are machined one branch at a time, from the inside
out (post-order: a region's sub-pockets first, nearest first, then the
region's own loops, so the last pass of every branch is its wall), never
jumping between separate pockets. A loop starts at its vertex nearest to where
the tool is; the move to it is a feed move with the tool down (`linked`) when
it is no longer than the tool radius: then the whole move lies inside the disc
the tool has just cleared at the previous pass's end, so it never leaves the
cleared area and never cuts outside the pocket. Other moves are rapids; the
separate pockets are ordered by the asymmetric TSP heuristic of cam.ordering.

With offset_count = -1 and a stepover larger than the tool radius, offset loops
alone would leave material where the pocket narrows between two levels (and in
the middle of its innermost regions); axis_cleanup() adds passes along the
medial axis there, so the whole pocket is cleared for any stepover up to the
tool diameter; a wider stepover is refused (check_stepover), naming the tool.

Loops are cut climb-milling for a clockwise spindle unless params["climb"] is
False (cam/direction.py): cleared from the inside out, every loop has the uncut
material towards the walls, i.e. on the right of the engine's region-on-the-left
loops, so climb keeps them (counter-clockwise around the pocket's outline,
clockwise around islands) and conventional reverses them.

Parameters (params dict, mm): depth, stepover, offset_count, tolerance,
stepdown (optional: depth levels every stepdown mm), stock_to_leave
(optional, left on the walls), climb (optional bool).
"""
from __future__ import annotations

from typing import Any

import numpy as np

from . import direction, ordering
from . import outlines as ol
from .loops2d import inside_even_odd
from .params import MAX_LOOPS, setting, within_budget
from .progress import checkpoint, progress_range
from .toolpath import Pass, Toolpath
from .tools import Tool


def pocket_distances(first: float, stepover: float, offset_count: int, max_clearance: float) -> list[float]:
    """The offset distances for offset_count (see the module docstring)."""
    if offset_count == 0 or offset_count < -1:
        raise ValueError(f"offset count must be -1 (whole pocket) or at least 1, got {offset_count}")
    if not first > 0:
        raise ValueError(f"the first offset distance must be positive, got {first:g} mm")
    if offset_count == 1:
        return [first]
    if not stepover > 0:
        raise ValueError(f"stepover must be positive, got {stepover:g} mm")
    count = offset_count if offset_count >= 2 else (max_clearance - first) / stepover
    within_budget("pocket", count, MAX_LOOPS, "offset loops",
                  f"a stepover of {stepover:g} mm: raise the stepover (or the offset count is too large)")
    if offset_count >= 2:
        return [first + k * stepover for k in range(offset_count)]
    out = []
    d = first
    while d < max_clearance and len(out) < 1_000_000:
        out.append(d)
        d = first + len(out) * stepover
    return out


def plan_loops(loops, level, component, parent, radius: float, climb: bool = True, origin=None, extra=None,
               skip=(), starts=None):
    """Order nested offset loops into branches.

    loops, level, component, parent: as returned by OutlineRegion.levels().
    extra: {component: [open chains (K, 2)]} cut after the component's sub-pockets and
    before its own loops, each from whichever end is nearer (axis_cleanup()).
    Returns a list of branches (one per separate pocket, i.e. per level-0
    component), each a list of (points (K, 2), linked) in cutting order (loops closed:
    first point repeated). skip: loop indices that shape the tree but are cut
    elsewhere (not emitted). starts: {root component: (x, y)} where the greedy order of
    that branch begins (default: the root region's centroid); its first pass is the
    deepest loop nearest that point.
    """
    extra = extra or {}
    skip = set(skip)
    members, children, roots = _pocket_tree(len(loops), component, parent)
    # Region on the left and cut from the inside out: the uncut material is on the right.
    loops = [direction.orient(np.asarray(L, dtype=np.float64), direction.RIGHT, climb) for L in loops]

    def nearest_distance(loop, pos):
        if pos is None:
            return 0.0
        return float(np.min(np.hypot(loop[:, 0] - pos[0], loop[:, 1] - pos[1])))

    def subtree_distance(c, pos):
        return min(nearest_distance(loops[m], pos) for m in members[c])

    def build(root, pos):
        out = []
        # Iterative post-order with greedy choice of the nearest pending child.
        stack = [(root, list(children.get(root, [])))]
        while stack:
            node, pending = stack[-1]
            if pending:
                k = min(range(len(pending)), key=lambda j: (subtree_distance(pending[j], pos), pending[j]))
                child = pending.pop(k)
                stack.append((child, list(children.get(child, []))))
                continue
            stack.pop()
            chains = extra.get(node, [])
            if chains:  # in one go, by the TSP heuristic, each from whichever end suits
                order, flipped = ordering.order_paths([c[0] for c in chains], [c[-1] for c in chains],
                                                      reversible=True, origin=pos)
                for i, flip in zip(order, flipped):
                    pts = chains[i][::-1] if flip else chains[i]
                    out.append((pts, pos is not None and float(np.hypot(*(pts[0] - pos))) <= radius * (1 - 1e-9)))
                    pos = pts[-1]
            own = [m for m in members[node] if m not in skip]
            while own:
                k = min(range(len(own)), key=lambda j: (nearest_distance(loops[own[j]], pos), own[j]))
                idx = own.pop(k)
                pts = ol.rotate_to_nearest(loops[idx], pos)
                linked = pos is not None and float(np.hypot(*(pts[0] - pos))) <= radius * (1 - 1e-9)
                out.append((pts, linked))
                pos = pts[-1]
        return out

    branches = []
    for r in roots:
        # Start each branch at its deepest first loop: begin from the centroid of the root region.
        start = None if starts is None else starts.get(r)
        start = loops[r].mean(axis=0) if start is None else np.asarray(start, dtype=np.float64)[:2]
        branches.append(build(r, start))
    # The first pass of a branch is never linked (it is reached by a rapid).
    for b in branches:
        if b:
            b[0] = (b[0][0], False)
    return branches


def _pocket_tree(n: int, component, parent):
    """(members, children, roots) of the pocket tree: the loops of each component, the
    components inside each, and the components inside none (see plan_loops)."""
    component = np.asarray(component, dtype=np.int64)
    parent = np.asarray(parent, dtype=np.int64)
    members: dict[int, list[int]] = {}
    children: dict[int, list[int]] = {}
    roots = []
    for i in range(n):
        c = int(component[i])
        if c < 0:
            c = i  # a hole loop whose region was not found: machine it on its own
        members.setdefault(c, []).append(i)
    for c in members:
        p = int(parent[c]) if c < n else -1
        if p >= 0 and p in members:
            children.setdefault(p, []).append(c)
        else:
            roots.append(c)
    return members, children, roots


def order_branches(branches, origin=None):
    """Branches (lists of passes) in the order the TSP heuristic gives."""
    branches = [b for b in branches if b]
    if not branches:
        return []
    starts = np.array([b[0][0][0][:2] for b in branches])
    ends = np.array([b[-1][0][-1][:2] for b in branches])
    order, _ = ordering.order_paths(starts, ends, reversible=False, origin=origin)
    return [branches[i] for i in order]


def axis_cleanup(region, distances, loops, level, comp, radius: float, tolerance: float,
                 filter_angle: float = 30.0, progress=None, cancel=None):
    """Medial-axis passes that finish what the offset loops leave when stepover > radius.

    A point farther than `radius` from every loop has its clearance between d_k + radius
    and d_(k+1) for some level k (or above the last level + radius). Following the ray
    from its nearest outline point onwards, the clearance grows until the medial axis;
    if the axis comes first, it does so within d_(k+1) - d_k - radius <= radius (stepover
    <= diameter), so a pass along the axis where its clearance lies in
    [d_k + radius, d_(k+1)] reaches it; otherwise the ray meets the loop at d_(k+1)
    within that distance. The axis is the V-carve one (filter_angle: the branches that a
    sampled convex curve sends towards its vertices are left out; on the lettering tests
    that leaves no measurable island while cutting the number of passes by 5; nor does it
    send spikes from the wobble of a densely sampled curve, so the chains stay few).
    Every piece is kept, however short: dropping those below the tolerance left material
    that a later pass then met conventional-milling (the roughing tests' climb oracle).
    These passes never gouge: their clearance is at least the first distance.
    Returns {component: [chain (K, 2)]}, each chain assigned to the smallest level-k region
    that contains it. progress, cancel: checked at every level (cam.progress.checkpoint).
    """
    out: dict[int, list[np.ndarray]] = {}
    level = np.asarray(level)
    comp = np.asarray(comp)
    areas = [abs(_area(L)) for L in loops]
    for k, d in enumerate(distances):
        checkpoint(progress, cancel, k / len(distances), "the floor clean-up")
        lo = d + radius
        hi = distances[k + 1] if k + 1 < len(distances) else float("inf")
        if lo >= hi or lo >= region.max_clearance:
            continue
        chains, _ = region.medial_axis(lo, hi, tolerance, filter_angle)
        if not chains:
            continue
        probes = np.array([ch[len(ch) // 2, :2] for ch in chains])
        owner = np.full(len(chains), -1)
        for i in sorted((i for i in range(len(loops)) if level[i] == k and comp[i] == i), key=lambda i: areas[i]):
            (x0, y0), (x1, y1) = loops[i].min(axis=0), loops[i].max(axis=0)
            todo = np.flatnonzero((owner < 0) & (x0 <= probes[:, 0]) & (probes[:, 0] <= x1) &
                                  (y0 <= probes[:, 1]) & (probes[:, 1] <= y1))
            if len(todo):
                owner[todo[inside_even_odd([loops[i]], probes[todo])]] = i
        for ch, i in zip(chains, owner):
            if i >= 0:
                out.setdefault(int(i), []).append(np.ascontiguousarray(ch[:, :2]))
    return out


def _area(L) -> float:
    x, y = L[:, 0], L[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def check_stepover(stepover: float, tool: Tool, what: str = "pocket") -> None:
    """Refuse a stepover wider than the tool: the passes would leave ridges of material between
    them that no clean-up pass reaches (axis_cleanup() clears for stepovers up to the diameter)."""
    if stepover > tool.diameter * (1 + 1e-9):
        raise ValueError(f"the {what}'s stepover {stepover:g} mm is wider than tool '{tool.name}' "
                         f"({tool.diameter:g} mm): material would be left between the passes; "
                         f"use a stepover of at most {tool.diameter:g} mm")


def pocket_passes(region, tool: Tool, params: dict[str, Any], top: float, tolerance: float,
                  progress=None, cancel=None) -> list[Pass]:
    """Passes of a pocket of the region for `tool` (progress, cancel: as for axis_cleanup)."""
    radius = tool.radius
    stepover = setting(params, "stepover", radius, positive=True)
    offset_count = int(params.get("offset_count", -1))
    if offset_count != 1:
        check_stepover(stepover, tool)
    depth = setting(params, "depth", 1.0, positive=True)
    stepdown = setting(params, "stepdown", 0.0, minimum=0.0)
    climb = bool(params.get("climb", True))
    first = radius + setting(params, "stock_to_leave", 0.0, minimum=0.0)
    distances = pocket_distances(first, stepover, offset_count, region.max_clearance)
    if not distances:
        return []
    loops, level, comp, parent, _ = region.levels(distances, tolerance)
    checkpoint(progress, cancel, 0.2, "the pocket")
    extra = {}
    if offset_count == -1:
        extra = axis_cleanup(region, distances, loops, level, comp, radius, tolerance,
                             progress=progress_range(progress, 0.2, 0.8), cancel=cancel)
    checkpoint(progress, cancel, 0.8, "the pocket")
    branches = order_branches(plan_loops(loops, level, comp, parent, radius, climb, extra=extra))
    passes: list[Pass] = []
    for branch in branches:
        for k, z in enumerate(ol.depth_levels(top, depth, stepdown)):
            for j, (pts, linked) in enumerate(branch):
                passes.append(Pass(ol.with_z(pts, z), linked=linked and j > 0))
    return passes


def pocket_operation(inputs, tool: Tool, params: dict[str, Any], progress=None, cancel=None) -> Toolpath:
    if tool.kind not in ("FLAT", "BULL", "BALL"):
        raise ValueError(f"pocketing needs a flat, bull or ball end mill, not a {tool.kind} tool "
                         "(use V-carve for V-bits)")
    tolerance = setting(params, "tolerance", 0.01, positive=True)
    region = ol.outline_region(inputs, params, progress_range(progress, 0.0, 0.4), cancel, tolerance)
    top = ol.top_z(inputs)
    passes = pocket_passes(region, tool, params, top, tolerance, progress_range(progress, 0.4, 1.0), cancel)
    if not passes:
        raise ValueError(f"the pocket is too narrow for a {tool.diameter:g} mm tool: no offset at "
                         f"{tool.radius:g} mm fits inside the outlines")
    return Toolpath(name="Pocket", tool=tool, passes=passes)
