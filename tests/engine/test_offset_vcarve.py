"""V-carve paths from the outline's Voronoi diagram, on lettering in Blender's font.

Checked with shapely (distances to the outline, areas), not with the engine itself.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

intaglio_native = pytest.importorskip("intaglio_native")
shapely = pytest.importorskip("shapely")
from shapely.geometry import MultiPoint, Point, Polygon  # noqa: E402
from shapely.ops import unary_union  # noqa: E402
from hypothesis import given, settings, strategies as st  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fixtures"))
import lettering  # noqa: E402
from shapes import star_loop  # noqa: E402

TOL = 0.005


even_odd = lettering.even_odd


@pytest.fixture(scope="module")
def words():
    text, loops = lettering.load("words")
    region = intaglio_native.OutlineRegion(loops)
    return text, loops, region, even_odd(loops)


def segments_of(loops):
    a = np.concatenate([L for L in loops])
    b = np.concatenate([np.roll(L, -1, axis=0) for L in loops])
    return a, b


def feet(p, a, b):
    """Distances from p to every outline segment and the nearest points on them."""
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.einsum("ij,ij->i", ab, ab), 0, 1)
    f = a + ab * t[:, None]
    return np.hypot(*(f - p).T), f


def cone_footprint(paths, tan_half):
    """The area the cone clears at the stock top: hulls of consecutive point discs."""
    parts = []
    for P in paths:
        r = -P[:, 2] * tan_half
        discs = [Point(p[:2]).buffer(max(ri, 1e-6), 16) for p, ri in zip(P, r)]
        for d0, d1 in zip(discs[:-1], discs[1:]):
            parts.append(d0.union(d1).convex_hull)
    return unary_union(parts)


@pytest.mark.parametrize("angle", [60.0, 90.0, 120.0])
def test_vcarve_points_sit_at_their_cone_clearance_inside_the_letters(words, angle):
    _, loops, region, poly = words
    paths, closed, r0 = region.vcarve(angle, math.inf, TOL)
    assert math.isinf(r0)
    assert len(paths) > 0 and len(closed) == len(paths)
    tan_half = math.tan(math.radians(angle) / 2)
    boundary = poly.boundary
    inside = poly.buffer(1e-9)
    for P in paths:
        assert P.shape[1] == 3 and np.all(P[:, 2] <= 1e-12)
        for p in P[:: max(1, len(P) // 25)]:
            assert inside.contains(Point(p[:2]))
            c = boundary.distance(Point(p[:2]))
            assert abs(c - (-p[2]) * tan_half) <= 1e-6
    # between the vertices too: the midpoints of the path's chords stay within TOL (3D) of the cone depth
    for P in paths[::5]:
        mid = 0.5 * (P[1:] + P[:-1])
        for p in mid[:: max(1, len(mid) // 10)]:
            c = boundary.distance(Point(p[:2]))
            assert abs(c - (-p[2]) * tan_half) <= TOL * (1 + tan_half)


def test_vcarve_points_are_on_the_medial_axis(words):
    _, loops, region, poly = words
    paths, _, _ = region.vcarve(90.0, math.inf, TOL)
    a, b = segments_of(region.loops)
    checked = 0
    for P in paths:
        for p in P[:: max(1, len(P) // 10)]:
            c = -p[2]
            if c < 20 * TOL:
                continue  # at a sharp corner the two feet meet at the corner itself
            d, f = feet(p[:2], a, b)
            near = f[d <= c + 1e-7]
            # two touching points of the maximal disc, well apart (at least 2c cos 75 deg)
            spread = np.max(np.hypot(*(near[:, None, :] - near[None, :, :]).transpose(2, 0, 1)))
            assert spread >= 0.5 * c, (p, c, spread)
            assert d.min() == pytest.approx(c, abs=1e-7)
            checked += 1
    assert checked > 100


def test_vcarve_cones_clear_the_letters(words):
    _, loops, region, poly = words
    angle = 90.0
    paths, _, _ = region.vcarve(angle, math.inf, TOL)
    cleared = cone_footprint(paths, math.tan(math.radians(angle) / 2))
    covered = cleared.intersection(poly).area / poly.area
    assert covered >= 0.97
    # and the cones never cut outside the letters (beyond the tolerance)
    assert cleared.difference(poly.buffer(2 * TOL)).area <= 1e-4 * poly.area


def test_clamped_vcarve_follows_the_floor_edge_and_leaves_a_floor(words):
    _, loops, region, poly = words
    angle, max_depth = 60.0, 0.25
    tan_half = math.tan(math.radians(angle) / 2)
    paths, closed, r0 = region.vcarve(angle, max_depth, TOL)
    assert r0 == pytest.approx(max_depth * tan_half)
    boundary = poly.boundary
    z = np.concatenate([P[:, 2] for P in paths])
    assert z.min() >= -max_depth - 1e-12
    assert np.any(z == -max_depth)
    for P in paths:
        for p in P[:: max(1, len(P) // 20)]:
            assert abs(boundary.distance(Point(p[:2])) - (-p[2]) * tan_half) <= 1e-6
    # the walls plus the floor (clearance > r0) cover the letters
    cleared = unary_union([cone_footprint(paths, tan_half), poly.buffer(-r0)])
    assert cleared.intersection(poly).area / poly.area >= 0.97
    # the module-level call is the region's, bit for bit (the floor is cam.vcarve's to plan)
    p2, c2, r2 = intaglio_native.vcarve(loops, angle, max_depth, TOL)
    assert r2 == r0 and c2 == closed and len(p2) == len(paths)
    assert all(np.array_equal(a, b) for a, b in zip(p2, paths))


def test_vcarve_chains_are_maximal(words):
    _, _, region, _ = words
    paths, closed, _ = region.vcarve(90.0, math.inf, TOL)
    ends = {}
    for P, c in zip(paths, closed):
        if c:
            assert np.array_equal(P[0], P[-1])
            continue
        for q in (P[0], P[-1]):
            key = tuple(np.round(q[:2], 9))
            ends[key] = ends.get(key, 0) + 1
    # edges meeting at a node are paired up: at most one chain ends at any node
    assert max(ends.values()) == 1
    # chains are long: far fewer chains than diagram edges on the axis
    assert len(paths) < sum(len(P) for P in paths) / 4


def test_sharp_corner_filter():
    # a square: the four corner bisectors are the whole medial axis (they meet at the centre)
    sq = [np.array([[0, 0], [4, 0], [4, 4], [0, 4]], float)]
    paths, _, _ = intaglio_native.vcarve(sq, 90.0)
    pts = np.concatenate(paths)
    corners = {(0, 0), (4, 0), (4, 4), (0, 4)}
    assert corners <= {tuple(np.round(p[:2], 9)) for p in pts}
    assert np.min(pts[:, 2]) == pytest.approx(-2.0)
    # a polygon close to a circle: no spikes to its vertices, only the centre region remains
    t = np.linspace(0, 2 * np.pi, 90, endpoint=False)
    circle = [np.stack([5 * np.cos(t), 5 * np.sin(t)], axis=1)]
    paths, _, _ = intaglio_native.vcarve(circle, 90.0)
    pts = np.concatenate(paths)
    assert np.all(np.hypot(pts[:, 0], pts[:, 1]) < 0.5)
    assert np.all(pts[:, 2] < -4.9)


def test_wobbling_dense_circle_sends_no_spikes():
    # A 40 mm circle of 30,000 points in float32 (as Blender stores a poly curve): the rounding
    # makes hundreds of vertices reflex by 1e-4 rad; their branches are spikes like those of the
    # convex vertices and are left out, so the axis is the centre's only (issue 17: the floor
    # clean-up of this circle once returned 94,279 chains).
    t = np.arange(30_000) * (2 * np.pi / 30_000)
    circle = np.stack([20 * np.cos(t), 20 * np.sin(t)], axis=1).astype(np.float32).astype(np.float64)
    sides = np.cross(np.roll(circle, -1, axis=0) - circle, circle - np.roll(circle, 1, axis=0))
    assert np.count_nonzero(sides < 0) > 100  # the wobble is there: reflex vertices
    region = intaglio_native.OutlineRegion([circle])
    chains = [len(region.medial_axis(lo, lo + 1.0, 0.01, 30.0)[0]) for lo in np.arange(2.0, 20.0, 1.0)]
    assert sum(chains) <= 10
    paths, _, _ = region.vcarve(90.0, np.inf, 0.01, 30.0)
    pts = np.concatenate(paths)
    assert np.all(np.hypot(pts[:, 0], pts[:, 1]) < 0.5)


def test_vcarve_rejects_bad_angles():
    sq = [np.array([[0, 0], [4, 0], [4, 4], [0, 4]], float)]
    for bad in (0.0, 180.0, -5.0):
        with pytest.raises(ValueError, match="angle"):
            intaglio_native.vcarve(sq, bad)


def test_vcarve_cancel_and_progress():
    _, loops = lettering.load("words")
    token = intaglio_native.CancelToken()
    token.cancel()
    with pytest.raises(intaglio_native.Cancelled):
        intaglio_native.vcarve(loops, 90.0, cancel=token)
    seen = []
    intaglio_native.vcarve(loops, 90.0, progress=lambda f: seen.append(f) or True)
    assert seen and seen[-1] == 1.0


def star_polygons():
    return star_loop(6, 30).map(lambda outer: [outer])


@settings(max_examples=25, deadline=None)
@given(star_polygons(), st.sampled_from([60.0, 90.0, 120.0]))
def test_random_polygons_vcarve(loops, angle):
    poly = even_odd(loops)
    tan_half = math.tan(math.radians(angle) / 2)
    paths, _, _ = intaglio_native.vcarve(loops, angle, tolerance=0.01)
    a, b = segments_of(loops)
    for P in paths:
        for p in P:
            d, _ = feet(p[:2], a, b)
            assert abs(d.min() - (-p[2]) * tan_half) <= 1e-6 * max(1.0, d.min())
            assert poly.buffer(1e-9).contains(Point(p[:2]))
    cleared = cone_footprint(paths, tan_half)
    assert cleared.intersection(poly).area >= 0.97 * poly.area
