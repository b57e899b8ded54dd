"""Profiles of lettering in Blender's font: outside, inside, on the line, depth levels, tabs."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("intaglio_native")
shapely = pytest.importorskip("shapely")
from shapely.geometry import LineString, Point, Polygon  # noqa: E402

from intaglio.cam import operations  # noqa: E402
from intaglio.cam.operations import OperationInputs  # noqa: E402
from intaglio.cam.tools import Tool  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fixtures"))
import lettering  # noqa: E402

TOL = 0.005
TOP = 2.0


even_odd = lettering.even_odd


@pytest.fixture(scope="module")
def words():
    _, loops = lettering.load("words")
    return loops, even_odd(loops)


def run(loops, side, diameter=0.4, **extra):
    tool = Tool(name="end mill", kind="FLAT", diameter=diameter)
    params = dict(depth=1.5, profile_side=side, tolerance=TOL, **extra)
    inputs = OperationInputs(loops=loops, stock_min=np.array([-5.0, -5, -10]), stock_max=np.array([80.0, 20, TOP]))
    [toolpath] = operations.compute("PROFILE", inputs, tool, params)
    return toolpath


@pytest.mark.parametrize("side,sign", [("OUTSIDE", 1), ("INSIDE", -1), ("ON", 0)])
def test_profile_runs_at_the_tool_radius_from_the_outline(words, side, sign):
    loops, poly = words
    tp = run(loops, side)
    boundary = poly.boundary
    for p in tp.passes:
        assert np.all(p.points[:, 2] == TOP - 1.5)
        assert np.allclose(p.points[0], p.points[-1])  # closed loops
        for q in p.points[::5]:
            d = boundary.distance(Point(q[:2]))
            assert abs(d - 0.2 * abs(sign)) <= TOL + 1e-9
            if sign:
                assert poly.contains(Point(q[:2])) == (sign < 0)
    # one closed pass per offset ring
    ref = poly.buffer(0.2 * sign, quad_segs=64) if sign else poly
    rings = sum(1 + len(g.interiors) for g in getattr(ref, "geoms", [ref]))
    assert len(tp.passes) == rings


def test_outside_profile_climbs_and_cuts_holes_before_their_letter(words):
    loops, poly = words
    tp = run(loops, "OUTSIDE")
    pieces = list(poly.geoms)
    seen_outer = set()
    for p in tp.passes:
        pts = p.points[:, :2]
        area = 0.5 * float(np.dot(pts[:-1, 0], pts[1:, 1]) - np.dot(pts[:-1, 1], pts[1:, 0]))
        letter = next(i for i, g in enumerate(pieces) if g.buffer(0.25).contains(Point(pts[0])))
        inside_letter = pieces[letter].contains(Point(pts[0]))  # a counter's loop lies in the letter's hole
        if area < 0:  # the outside of a letter: clockwise (part on the right: climb, M3)
            seen_outer.add(letter)
        else:
            assert letter not in seen_outer, "a hole is cut after the letter around it"
        assert not inside_letter


def test_depth_levels_ramp_down_linked_in_the_slot(words):
    loops, _ = words
    tp = run(loops, "OUTSIDE", stepdown=0.6)
    zs = sorted({round(float(p.points[:, 2].min()), 9) for p in tp.passes})
    assert zs == pytest.approx([TOP - 1.5, TOP - 1.2, TOP - 0.6])
    for prev, cur in zip(tp.passes[:-1], tp.passes[1:]):
        if cur.linked:  # from where the level above ended, down along the loop at 30 degrees
            assert np.allclose(prev.points[-1], cur.points[0])
            pts = cur.points
            dz, run_xy = np.diff(pts[:, 2]), np.hypot(*np.diff(pts[:, :2], axis=0).T)
            assert (dz >= -np.tan(np.radians(30.0)) * run_xy - 1e-9).all()
            assert pts[:, 2].min() < cur.points[0, 2]


def test_tabs_leave_material_of_the_asked_width(words):
    loops, poly = words
    big = [L * 4 for L in loops[:1]]  # one large letter
    tp = run(big, "OUTSIDE", diameter=1.0, stepdown=0.5, tabs=3, tab_width=2.0, tab_height=0.5)
    last = [p for p in tp.passes if p.points[:, 2].min() == pytest.approx(TOP - 1.5)]
    assert last
    for p in last:
        pts = p.points
        assert pts[:, 2].max() == pytest.approx(TOP - 1.0)
        high = np.abs(pts[:, 2] - (TOP - 1.0)) < 1e-9
        # path length over the tab tops: 3 * (tab width + tool diameter)
        seg = np.hypot(*np.diff(pts[:, :2], axis=0).T)
        both_high = high[:-1] & high[1:]
        assert seg[both_high].sum() == pytest.approx(3 * 3.0, abs=1e-6)
        # up at a tab's start, back down at 30 degrees after it: no move plunges
        dz = np.diff(pts[:, 2])
        assert (dz[dz < 0] >= -np.tan(np.radians(30.0)) * seg[dz < 0] - 1e-9).all()
        assert (dz > 0).sum() == 3 and (dz < 0).sum() >= 3
    with pytest.raises(ValueError, match="tabs"):
        run(loops, "OUTSIDE", tabs=4, tab_width=5.0, tab_height=0.5)
    # a tab as tall as the cut (the fuzz's 1e6 mm one rose to z = 999999, above the safe height)
    with pytest.raises(ValueError, match="tab height 1.5 mm is not less than the profile's depth 1.5 mm"):
        run(big, "OUTSIDE", diameter=1.0, tabs=3, tab_width=2.0, tab_height=1.5)


def test_profile_errors(words):
    loops, _ = words
    with pytest.raises(ValueError, match="profile side"):
        run(loops, "SIDEWAYS")
    with pytest.raises(ValueError, match="no inside profile fits"):
        run(loops, "INSIDE", diameter=3.0)
    with pytest.raises(ValueError, match="depth"):
        operations.compute("PROFILE", OperationInputs(loops=loops), Tool(name="t"), dict(depth=0.0, profile_side="ON"))
