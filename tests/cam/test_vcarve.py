"""The V-carve operation on lettering in Blender's font."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

intaglio_native = pytest.importorskip("intaglio_native")
shapely = pytest.importorskip("shapely")
from shapely.geometry import LineString, Point, Polygon  # noqa: E402
from shapely.ops import unary_union  # noqa: E402

from intaglio.cam import operations, ordering, vcarve  # noqa: E402
from intaglio.cam.operations import OperationInputs  # noqa: E402
from intaglio.cam.tools import Tool  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fixtures"))
import lettering  # noqa: E402

TOL = 0.005
TOP = 1.0


even_odd = lettering.even_odd


@pytest.fixture(scope="module")
def words():
    _, loops = lettering.load("words")
    return loops, even_odd(loops)


def inputs(loops):
    return OperationInputs(loops=loops, stock_min=np.array([-5.0, -5, -10]), stock_max=np.array([80.0, 20, TOP]))


def footprint(passes, tan_half):
    parts = []
    for p in passes:
        r = np.maximum((TOP - p.points[:, 2]) * tan_half, 1e-6)
        discs = [Point(q[:2]).buffer(ri, 16) for q, ri in zip(p.points, r)]
        parts += [a.union(b).convex_hull for a, b in zip(discs[:-1], discs[1:])]
    return unary_union(parts)


def test_vcarve_operation_carves_the_letters(words):
    loops, poly = words
    tool = Tool(name="V60", kind="V", diameter=6.0, angle=60.0)
    [tp] = operations.compute("VCARVE", inputs(loops), tool, dict(max_depth=10.0, tolerance=TOL))
    assert tp.kind == "VCARVE" and tp.part == ""  # one toolpath: no floor tool
    tan_half = math.tan(math.radians(30))
    boundary = poly.boundary
    for p in tp.passes:
        assert np.all(p.points[:, 2] <= TOP + 1e-12)
        for q in p.points[:: max(1, len(p.points) // 10)]:
            assert abs(boundary.distance(Point(q[:2])) - (TOP - q[2]) * tan_half) <= 1e-6
    cut = footprint(tp.passes, tan_half)
    assert cut.intersection(poly).area >= 0.97 * poly.area
    assert cut.difference(poly.buffer(2 * TOL)).area <= 1e-4 * poly.area


def test_rapids_are_ordered(words):
    loops, _ = words
    tool = Tool(name="V90", kind="V", diameter=6.0, angle=90.0)
    [tp] = operations.compute("VCARVE", inputs(loops), tool, dict(max_depth=10.0, tolerance=TOL))
    starts = np.array([p.points[0, :2] for p in tp.passes])
    ends = np.array([p.points[-1, :2] for p in tp.passes])
    n = len(tp.passes)
    ours = ordering.rapid_length(starts, ends, list(range(n)), [False] * n)
    # the same chains in the engine's order are much worse
    import intaglio_native
    raw, _, _ = intaglio_native.vcarve(loops, 90.0, 10.0, TOL)
    rs = np.array([p[0, :2] for p in raw])
    re = np.array([p[-1, :2] for p in raw])
    assert ours < 0.5 * ordering.rapid_length(rs, re, list(range(len(raw))), [False] * len(raw))
    # every chain is used once
    assert sorted(len(p.points) for p in tp.passes) == sorted(len(p) for p in raw)


def test_depth_limit_with_tip_floor(words):
    loops, poly = words
    tool = Tool(name="V60", kind="V", diameter=6.0, angle=60.0)
    [tp] = operations.compute("VCARVE", inputs(loops), tool, dict(max_depth=0.25, stepover=0.05, tolerance=TOL))
    z = np.concatenate([p.points[:, 2] for p in tp.passes])
    assert z.min() == pytest.approx(TOP - 0.25)
    tan_half = math.tan(math.radians(30))
    # floor passes run at least r0 + stepover / 2 from the outline; the walls' passes (the
    # axis and the floor's edge at r0) closer
    r0 = 0.25 * tan_half
    boundary = poly.boundary
    at_floor = [bool(np.all(p.points[:, 2] == TOP - 0.25)) and
                boundary.distance(Point(p.points[0, :2])) > r0 + 0.025 for p in tp.passes]
    cut = footprint([p for p, f in zip(tp.passes, at_floor) if not f], tan_half)
    # the walls and the V-bit's floor passes together clear the letters
    floor_r0 = 0.25 * tan_half
    floor = unary_union([LineString(p.points[:, :2]).buffer(0.05 / 2 + 1e-3, quad_segs=4)
                         for p, f in zip(tp.passes, at_floor) if f])
    covered = unary_union([cut, floor]).intersection(poly).area
    assert covered >= 0.97 * poly.area
    # every point of the floor lies within stepover / 2 of a move at floor depth (the ridges the
    # tip leaves are at most stepover / (2 tan(angle / 2)) high): the offsets, the floor's edge
    # and the medial-axis clean-up where the letters narrow
    moves = []
    for p in tp.passes:
        P = p.points
        low = (P[:-1, 2] == TOP - 0.25) & (P[1:, 2] == TOP - 0.25)
        moves += [LineString([P[i, :2], P[i + 1, :2]]) for i in np.flatnonzero(low)]
    reach = unary_union([m.buffer(0.05 / 2 + 1e-3, quad_segs=8) for m in moves])
    left = poly.buffer(-floor_r0).difference(reach)
    worst = max((shapely.maximum_inscribed_circle(g, 1e-4).length
                 for g in getattr(left, "geoms", [left]) if g.area > 1e-10), default=0.0)
    assert worst <= 2 * TOL


def test_depth_limit_with_floor_tool(words):
    loops, poly = words
    tool = Tool(name="V60", kind="V", diameter=6.0, angle=60.0)
    flat = Tool(name="flat", kind="FLAT", diameter=0.2, number=2)
    floor, tp = operations.compute("VCARVE", inputs(loops), tool, dict(max_depth=0.25, stepover=0.08, tolerance=TOL,
                                                                       floor_tool=flat), name="Sign")
    assert floor.tool == flat and floor.passes and floor.part == "floor" and tp.tool == tool
    assert (floor.name, tp.name) == ("Sign (floor)", "Sign")
    r0 = 0.25 * math.tan(math.radians(30))
    boundary = poly.boundary
    for p in floor.passes:
        assert np.all(p.points[:, 2] == pytest.approx(TOP - 0.25))
        for q in p.points[::7]:
            assert boundary.distance(Point(q[:2])) >= r0 + 0.1 - TOL
    # the flat tool clears the floor region
    floor_region = poly.buffer(-r0, quad_segs=64)
    reach = floor_region.buffer(-0.1).buffer(0.1)
    cleared = unary_union([LineString(p.points[:, :2]).buffer(0.1, quad_segs=32) for p in floor.passes])
    assert reach.difference(cleared).area <= 0.01 * reach.area


def test_depth_is_limited_by_the_cone():
    tool = Tool(name="small V", kind="V", diameter=1.0, angle=90.0)
    assert vcarve.depth_limit(tool, 5.0) == pytest.approx(0.5)
    assert vcarve.depth_limit(tool, 0.2) == pytest.approx(0.2)


def test_vcarve_needs_a_v_bit(words):
    loops, _ = words
    with pytest.raises(ValueError, match="needs a V-bit"):
        operations.compute("VCARVE", inputs(loops), Tool(name="flat"), dict(max_depth=1.0))


def _circle(n, radius=20.0):
    """A closed polyline of n points on a circle, in float32 as Blender stores curve points."""
    t = np.arange(n) * (2 * np.pi / n)
    return np.stack([radius * np.cos(t), radius * np.sin(t)], axis=1).astype(np.float32).astype(np.float64)


def _rings(tp):
    """(z, mean radius) of each pass of a V-carve of a circle about the origin, sorted."""
    out = []
    for p in tp.passes:
        rho = np.hypot(p.points[:, 0], p.points[:, 1])
        out.append((float(p.points[:, 2].mean()), float(rho.mean()), float(np.ptp(rho)), float(np.ptp(p.points[:, 2]))))
    return sorted(out)


def test_densely_sampled_circle_carves_like_a_coarse_one():
    # Issue 17: a 40 mm circle drawn as a poly curve of 30,000 points once hung the V-carve
    # (tens of thousands of clean-up chains ordered one by one). It now carves the same
    # floor rings as the 1,000-point circle, within the tolerance.
    tol = 0.01
    tool = Tool(name="V90", kind="V", diameter=6.0, angle=90.0)
    params = dict(max_depth=3.0, tolerance=tol, stepover=0.5)
    [coarse], [dense] = (operations.compute("VCARVE", OperationInputs(loops=[_circle(n)]), tool, params)
                         for n in (1_000, 30_000))
    a, b = _rings(coarse), _rings(dense)
    assert len(a) == len(b) and len(b) < 50
    for (za, ra, _, _), (zb, rb, spread, zspread) in zip(a, b):
        assert zb == pytest.approx(za, abs=1e-9) and zb == pytest.approx(-3.0)  # every ring on the floor
        assert rb == pytest.approx(ra, abs=tol) and spread <= 2 * tol and zspread == 0.0
    assert sum(len(p.points) for p in dense.passes) <= sum(len(p.points) for p in coarse.passes)


def test_vcarve_reports_progress_past_the_diagram_and_cancels():
    _, loops = lettering.load("words")
    tool = Tool(name="V60", kind="V", diameter=6.0, angle=60.0)
    params = dict(max_depth=0.25, stepover=0.05, tolerance=TOL)
    seen = []
    operations.compute("VCARVE", inputs(loops), tool, params, progress=lambda f: seen.append(f) or True)
    assert max(seen) <= 1.0 and any(0.5 < f < 1.0 for f in seen)  # not stuck at 100% while the floor is planned
    late = lambda f: f < 0.6  # noqa: E731  (the user presses Esc while the floor is planned)
    with pytest.raises(intaglio_native.Cancelled):
        operations.compute("VCARVE", inputs(loops), tool, params, progress=late)
