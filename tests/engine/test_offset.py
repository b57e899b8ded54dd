"""Outline preparation and exact offsets, checked against shapely's buffer.

The lettering is Blender's built-in font (tests/fixtures/lettering_make.py
writes the fixture through the add-on's own scene/outlines.py).
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

intaglio_native = pytest.importorskip("intaglio_native")
shapely = pytest.importorskip("shapely")
from shapely.geometry import Point, Polygon  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fixtures"))
import lettering  # noqa: E402
from shapes import star_loop  # noqa: E402

from hypothesis import given, settings, strategies as st  # noqa: E402


even_odd = lettering.even_odd


@pytest.fixture(scope="module")
def words():
    text, loops = lettering.load("words")
    return text, loops, intaglio_native.OutlineRegion(loops)


def signed_area(L):
    x, y = L[:, 0], L[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


# ---- outline preparation ----

def test_prepare_nests_and_orients_lettering(words):
    text, loops, _ = words
    out, depth, parent, source = intaglio_native.prepare_outlines(loops)
    assert len(out) == len(loops)
    polys = [Polygon(L) for L in loops]
    for i, L in enumerate(out):
        s = int(source[i])
        # depth = number of other loops containing it (shapely decides)
        inside = [j for j in range(len(loops)) if j != s and polys[j].contains(Point(loops[s][0]))]
        assert depth[i] == len(inside)
        assert (signed_area(L) > 0) == (depth[i] % 2 == 0)
        if depth[i] > 0:
            assert int(source[parent[i]]) in inside
            # the innermost container: the parent's depth is one less
            assert depth[parent[i]] == depth[i] - 1
        else:
            assert parent[i] == -1
    # the text has holes (o, a, 8, &, B, R, d, e)
    assert (np.asarray(depth) == 1).sum() >= 8


def test_prepare_cleans_repeats_spikes_and_collinear_points():
    raw = np.array([[0, 0], [1, 0], [2, 0], [2, 0], [2, 1], [1.5, 1], [3, 1], [0, 1], [0, 0]], float)
    out, depth, parent, source = intaglio_native.prepare_outlines([raw])
    # (2,0)(2,0) repeated, (1,0) collinear, (1.5,1)->(3,1) a spike back along the top edge,
    # the closing point repeated: a plain rectangle is left
    assert out[0].shape == (4, 2)
    assert sorted(map(tuple, out[0])) == [(0, 0), (0, 1), (2, 0), (2, 1)]
    assert signed_area(out[0]) > 0


def test_clockwise_input_is_turned_counter_clockwise():
    sq = np.array([[0, 0], [0, 1], [1, 1], [1, 0]], float)
    out, *_ = intaglio_native.prepare_outlines([sq])
    assert signed_area(out[0]) > 0


def test_self_crossing_names_loop_and_point():
    ok = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], float)
    bow = np.array([[20, 0], [22, 2], [22, 0], [20, 2]], float)
    with pytest.raises(ValueError, match=r"loop 1 crosses or touches itself at \(21, 1\)"):
        intaglio_native.prepare_outlines([ok, bow])


def test_crossing_loops_are_named():
    a = np.array([[0, 0], [4, 0], [4, 4], [0, 4]], float)
    with pytest.raises(ValueError, match=r"loops 0 and 1 cross or touch at"):
        intaglio_native.prepare_outlines([a, a + [2, 1]])


def test_tiny_touches_are_pulled_apart():
    a = np.array([[0, 0], [4, 0], [4, 4], [0, 4]], float)
    b = np.array([[4, 1], [6, 1], [6, 3], [4, 3]], float)  # two corners on a's right edge
    out, depth, parent, source = intaglio_native.prepare_outlines([a, b])
    assert list(depth) == [0, 0]
    moved = out[1]
    # the touching corners moved off the edge by a hair (1000 x the merge distance), outward
    nearest = np.min(np.hypot(moved[:, None, 0] - b[None, :, 0], moved[:, None, 1] - b[None, :, 1]), axis=1)
    assert np.all(nearest < 1e-5)
    assert np.all(moved[:, 0] > 4.0)
    assert Polygon(out[0]).disjoint(Polygon(out[1]))
    # a loop pinched against itself: a vertex on its own far edge
    pinch = np.array([[0, 0], [6, 0], [6, 4], [3, 4], [3, 0.0], [2, 4], [0, 4]], float)
    (p,), _, _, _ = intaglio_native.prepare_outlines([pinch])
    assert Polygon(p).is_valid and abs(Polygon(p).area - Polygon(pinch).buffer(0).area) < 1e-4
    # a real overlap is an error
    with pytest.raises(ValueError, match="cross or touch"):
        intaglio_native.prepare_outlines([a, np.array([[0.5, 0.5], [3, 0.5], [3, 5], [0.5, 5]], float)])


def test_bad_loops_are_named():
    with pytest.raises(ValueError, match="loop 0 point 1 is not finite"):
        intaglio_native.prepare_outlines([np.array([[0, 0], [np.nan, 1], [1, 0]])])
    with pytest.raises(ValueError, match="loop 0 has fewer than 3 distinct points"):
        intaglio_native.prepare_outlines([np.array([[0, 0], [1, 1], [0, 0]], float)])
    with pytest.raises(ValueError, match=r"loop 0 must have shape \(N, 2\)"):
        intaglio_native.prepare_outlines([np.zeros((4, 3))])
    with pytest.raises(ValueError, match="list of"):
        intaglio_native.prepare_outlines(np.zeros((4, 2)))


# ---- offsets against shapely ----

@pytest.mark.parametrize("distance", [0.05, 0.2, 0.45, -0.3, -1.5])
def test_offset_matches_shapely_buffer(words, distance):
    _, loops, region = words
    tol = 0.002
    mine = region.offset(distance, tol)
    ref = even_odd(loops).buffer(-distance, quad_segs=256)
    got = even_odd(mine)
    assert got.is_valid
    # same topology: one offset loop per ring of the reference
    ref_rings = sum(1 + len(p.interiors) for p in getattr(ref, "geoms", [ref]))
    assert len(mine) == ref_rings
    # boundaries within the tolerance of each other (plus shapely's own chord error)
    assert got.boundary.hausdorff_distance(ref.boundary) <= tol + 1e-4
    # arcs are sampled by chords within tol: the area differs by less than tol * perimeter
    assert abs(got.area - ref.area) <= tol * ref.length
    # every loop has its region on the left: outer loops counter-clockwise, holes clockwise,
    # so the signed areas add up to the region's area
    assert sum(signed_area(L) for L in mine) == pytest.approx(got.area, rel=1e-9)


def test_offset_points_are_at_the_distance(words):
    _, loops, region = words
    boundary = even_odd(loops).boundary
    for d in (0.1, -0.4):
        for L in region.offset(d, 0.001):
            dist = np.array([boundary.distance(Point(p)) for p in L[::7]])
            assert np.all(np.abs(dist - abs(d)) <= 1.1e-3)


def test_offset_primitives_are_exact_lines_and_arcs(words):
    _, loops, region = words
    outline_vertices = np.concatenate(region.loops)
    boundary = even_odd(loops).boundary
    for d in (0.15, -0.25):
        prims = region.offset_primitives(d)
        assert len(prims) == len(region.offset(d, 0.01))
        for P in prims:
            assert P.shape[1] == 8
            # continuous and closed
            assert np.allclose(P[:, 3:5], np.roll(P[:, 1:3], -1, axis=0), atol=1e-9)
            arcs = P[P[:, 0] == 1]
            lines = P[P[:, 0] == 0]
            # arcs: radius |d| about an outline vertex, convex side only (erosion: clockwise)
            r0 = np.hypot(arcs[:, 1] - arcs[:, 5], arcs[:, 2] - arcs[:, 6])
            r1 = np.hypot(arcs[:, 3] - arcs[:, 5], arcs[:, 4] - arcs[:, 6])
            assert np.allclose(r0, abs(d), atol=1e-9) and np.allclose(r1, abs(d), atol=1e-9)
            dv = np.min(np.hypot(arcs[:, 5, None] - outline_vertices[None, :, 0],
                                 arcs[:, 6, None] - outline_vertices[None, :, 1]), axis=1)
            assert np.all(dv <= 1e-9)
            assert np.all(arcs[:, 7] == (1 if d < 0 else 0))
            # lines: both ends and the middle at distance |d| from the outline
            for row in lines[::5]:
                for t in (0.0, 0.5, 1.0):
                    p = row[1:3] * (1 - t) + row[3:5] * t
                    assert abs(boundary.distance(Point(p)) - abs(d)) <= 1e-7
            assert np.all(np.isnan(lines[:, 5:7]))


def test_module_level_offset_equals_region_offset(words):
    _, loops, region = words
    a = intaglio_native.offset(loops, 0.2, 0.01)
    b = region.offset(0.2, 0.01)
    assert len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b))
    p = intaglio_native.offset_primitives(loops, -0.2)
    assert len(p) == len(region.offset_primitives(-0.2))


def test_offset_vanishes_beyond_the_widest_point(words):
    _, _, region = words
    assert region.offset(region.max_clearance + 1e-6, 0.01) == []
    assert region.offset(region.max_clearance * 0.98, 0.01) != []


def test_max_clearance_is_the_largest_inscribed_circle(words):
    _, loops, region = words
    poly = even_odd(loops)
    ref = max(shapely.maximum_inscribed_circle(p, 1e-4).length for p in poly.geoms)
    assert region.max_clearance == pytest.approx(ref, abs=2e-4)


def test_offset_zero_returns_the_prepared_outline(words):
    _, loops, region = words
    out = region.offset(0.0, 0.01)
    assert len(out) == len(loops)
    assert even_odd(out).symmetric_difference(even_odd(loops)).area < 1e-9


def test_rectangle_offsets_exactly():
    sq = [np.array([[0, 0], [10, 0], [10, 6], [0, 6]], float)]
    inner = intaglio_native.offset(sq, 1.0, 0.01)
    assert len(inner) == 1
    assert sorted(map(tuple, np.round(inner[0], 12))) == [(1, 1), (1, 5), (9, 1), (9, 5)]
    outer = intaglio_native.offset_primitives(sq, -1.0)[0]
    assert (outer[:, 0] == 1).sum() == 4 and (outer[:, 0] == 0).sum() == 4
    length = sum(math.hypot(r[3] - r[1], r[4] - r[2]) for r in outer if r[0] == 0)
    assert length == pytest.approx(32.0)


def test_bad_offset_arguments():
    sq = [np.array([[0, 0], [10, 0], [10, 6], [0, 6]], float)]
    with pytest.raises(ValueError, match="tolerance"):
        intaglio_native.offset(sq, 1.0, 0.0)
    with pytest.raises(ValueError, match="finite"):
        intaglio_native.offset(sq, float("nan"), 0.01)
    with pytest.raises(ValueError, match="no loops"):
        intaglio_native.offset([], 1.0, 0.01)


# ---- pocket levels ----

def test_levels_nest_inside_their_parents(words):
    _, loops, region = words
    ds = [0.1 + 0.08 * k for k in range(6)]
    out, level, comp, parent, local_max = region.levels(ds, 0.005)
    assert set(level) <= set(range(len(ds)))
    # local_max: the largest clearance inside the loop's region, at least its own distance,
    # at most the region's maximum, and equal over a component
    assert np.all(local_max >= np.asarray(ds)[level] - 1e-12)
    assert np.all(local_max <= region.max_clearance + 1e-12)
    assert np.allclose(local_max, local_max[comp])
    assert np.max(local_max) == pytest.approx(region.max_clearance)
    polys = [Polygon(L) for L in out]
    for i, L in enumerate(out):
        ccw = signed_area(L) > 0
        if ccw:
            assert comp[i] == i
        else:
            assert comp[i] >= 0 and level[comp[i]] == level[i] and polys[comp[i]].contains(Point(L[0]))
        if level[i] == 0:
            assert parent[i] == -1
        else:
            p = parent[i]
            assert level[p] == level[i] - 1 and signed_area(out[p]) > 0
            assert polys[p].contains(polys[i].exterior if ccw else Point(L[0]))
    # the same loops as single offsets
    for k, d in enumerate(ds):
        assert sum(1 for x in level if x == k) == len(region.offset(d, 0.005))


# ---- random shapes (hypothesis) ----

@st.composite
def star_polygons(draw):
    """A polygon star-shaped about the origin (angles jittered around the full turn), maybe with a hole."""
    outer = draw(star_loop(8, 40))
    n = len(outer)
    loops = [outer]
    if draw(st.booleans()):
        # the widest gap between angles is 1.8 turns/n <= 0.45 turns... keep the hole well inside
        r = 0.5 * float(np.linalg.norm(outer, axis=1).min()) * math.cos(math.pi * 1.8 / n)
        k = draw(st.integers(3, 12))
        t = np.linspace(0, 2 * math.pi, k, endpoint=False) + draw(st.floats(0, 1))
        loops.append(np.stack([r * np.cos(t), r * np.sin(t)], axis=1))
    return loops


@settings(max_examples=40, deadline=None)
@given(star_polygons(), st.floats(-2.0, 2.0).filter(lambda d: abs(d) > 0.02))
def test_random_polygon_offsets_match_shapely(loops, distance):
    poly = even_odd(loops)
    if not poly.is_valid:
        return
    tol = 0.002
    mine = intaglio_native.offset(loops, distance, tol)
    ref = poly.buffer(-distance, quad_segs=256)
    got = even_odd(mine)
    # our loops: every point at |distance| from the outline, on the right side
    outline = poly.boundary
    for L in mine:
        for p in L[:: max(1, len(L) // 16)]:
            assert abs(outline.distance(Point(p)) - abs(distance)) <= tol + 1e-9
            assert poly.contains(Point(p)) == (distance > 0)
    # shapely's rings: each one is ours (within tolerance), or GEOS kept a ring that should have
    # collapsed (GEOS 3.14 does, e.g. a regular octagon of inradius 1.85 eroded by 2 keeps
    # 0.077 mm^2): such a ring does not lie at |distance| from the outline
    rings = [r for g in getattr(ref, "geoms", [ref]) if not g.is_empty for r in [g.exterior, *g.interiors]]
    ours = got.boundary
    kept = []
    for r in rings:
        if r.length < 4 * tol:
            continue  # a ring within tol of a point: the offset distance is the inscribed radius
        pts = np.asarray(r.coords)[:: max(1, len(r.coords) // 32)]
        offset_ring = all(abs(outline.distance(Point(q)) - abs(distance)) <= 1e-3 for q in pts)
        if not offset_ring:
            assert max(outline.distance(Point(q)) for q in pts) < abs(distance) - tol
            continue
        kept.append(r)
        assert ours.hausdorff_distance(r) <= tol + 2e-4 if len(mine) == 1 else \
            max(ours.distance(Point(q)) for q in pts) <= tol + 2e-4
    assert len(kept) == len([L for L in mine if Polygon(L).length >= 4 * tol])
    if not mine:
        assert distance > 0
        assert shapely.maximum_inscribed_circle(poly, 1e-5).length <= distance + 1e-4


def test_levels_are_the_same_at_any_thread_count(words):
    _, _, region = words
    ds = [0.05 * (k + 1) for k in range(8)]
    one = region.levels(ds, 0.005, threads=1)
    two = region.levels(ds, 0.005, threads=2)
    many = region.levels(ds, 0.005, threads=0)
    for other in (two, many):
        assert len(one[0]) == len(other[0])
        assert all(np.array_equal(a, b) for a, b in zip(one[0], other[0]))
        for k in range(1, 5):
            assert np.array_equal(one[k], other[k])
