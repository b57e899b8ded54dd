"""intaglio_native.drop_cutter: invariants that need no peer.

- no gouge: at every result the cutter's lower surface is on or above densely
  sampled points of the mesh under its footprint;
- tight: the reported contact is a point of the mesh that the cutter touches
  (so the tip could not be any lower), and no sample supports a higher tip;
- the offset-ellipse torus edge test agrees with a plain 1-D maximisation;
- the tapered ball nose agrees to 1e-6 mm with an independent maximisation
  over each triangle (dropcutter_reference.exact_drop_height);
- the same bits at any thread count; floor, bad input, progress and cancel.
The comparisons with opencamlib are in test_dropcutter_ocl.py.
"""
from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

import intaglio_native as ig

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"


def _load(name: str):
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, FIXTURES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


ref = _load("dropcutter_reference")

CUTTERS = {
    "flat": ig.FlatCutter(6.0, 20.0),
    "ball": ig.BallCutter(6.0, 20.0),
    "bull": ig.BullCutter(6.0, 1.0, 20.0),
    "v90": ig.VCutter(6.0, 90.0, 20.0),
    "v30": ig.VCutter(4.0, 30.0, 20.0),
    "taper5": ig.TaperedBallCutter(6.0, 0.5, 5.0, 20.0),
}

coord = st.floats(-5.0, 5.0, allow_nan=False, allow_infinity=False)


@st.composite
def triangles(draw):
    """A triangle, often steep or nearly vertical (two corners almost above each other)."""
    p = np.array([[draw(coord), draw(coord), draw(coord)] for _ in range(3)])
    style = draw(st.sampled_from(["any", "steep", "near_vertical", "level"]))
    if style == "steep":
        p[:, 2] *= draw(st.floats(3.0, 30.0))
    elif style == "near_vertical":
        eps = draw(st.floats(1e-6, 1e-2))
        p[1, :2] = p[0, :2] + eps * np.array([draw(st.floats(-1, 1)), draw(st.floats(-1, 1))])
        p[1, 2] = p[0, 2] + draw(st.floats(2.0, 10.0))
    elif style == "level":
        p[:, 2] = p[0, 2]
    return p


def _cutter_strategy():
    return st.one_of(
        st.builds(ig.FlatCutter, st.floats(0.5, 12.0), st.just(20.0)),
        st.builds(ig.BallCutter, st.floats(0.5, 12.0), st.just(20.0)),
        st.floats(0.5, 12.0).flatmap(
            lambda d: st.builds(ig.BullCutter, st.just(d), st.floats(0.05, d / 2), st.just(20.0))),
        st.builds(ig.VCutter, st.floats(0.5, 12.0), st.floats(20.0, 160.0), st.just(20.0)),
        _tapered_strategy(),
    )


def _tapered_strategy():
    """Tapered ball noses from relief bits (tip 0.1 mm, 1 degree) to stubby ones (60 degrees)."""
    return st.floats(0.5, 12.0).flatmap(
        lambda d: st.builds(ig.TaperedBallCutter, st.just(d), st.floats(0.02, 0.49 * d), st.floats(1.0, 60.0),
                            st.just(20.0)))


def _check(V, T, cutter, xy, spacing=0.02, floor=-1e3):
    """Run drop_cutter_contacts and check no-gouge and tightness; returns (z, kind)."""
    s = ig.Surface(V, T)
    z, cc, kind = ig.drop_cutter_contacts(s, cutter, xy, floor=floor)
    z_only = ig.drop_cutter(s, cutter, xy, floor=floor)
    np.testing.assert_array_equal(z, z_only)
    samples = ref.dense_samples(V, T, spacing)
    grid = ref.SampleGrid(samples, cutter.radius)
    depth = ref.gouge_depths(cutter, grid, xy, z)
    assert np.all(depth <= 1e-9), f"gouge of {depth.max():.3g} mm at point {int(np.argmax(depth))}"
    hit = kind != 0
    # kind 0: the floor holds the cutter (nothing higher under it)
    assert np.all(z[~hit] == floor)
    assert np.all(np.isnan(cc[~hit]))
    # a contact: on the mesh, inside the footprint, touching the cutter surface
    kind_name, R, r, half = ref.cutter_params(cutter)
    rho = np.hypot(cc[hit, 0] - xy[hit, 0], cc[hit, 1] - xy[hit, 1])
    assert np.all(rho <= R * (1 + 1e-9) + 1e-12)
    touch = cc[hit, 2] - ref.profile_height(kind_name, R, r, half, np.minimum(rho, R))
    np.testing.assert_allclose(touch, z[hit], rtol=0, atol=1e-9)
    assert np.all(ref.on_mesh(V, T, cc[hit], tol=1e-7))
    return z, kind


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tri=triangles(), cutter=_cutter_strategy(), seed=st.integers(0, 2**31))
def test_random_triangle_no_gouge_and_tight(tri, cutter, seed):
    T = np.array(np.array([[0, 1, 2]]))
    assume(ig.Surface(tri, T).triangle_count == 1)
    rng = np.random.default_rng(seed)
    xy = np.concatenate([rng.uniform(-5 - cutter.radius, 5 + cutter.radius, (12, 2)), tri[:, :2]])
    _check(tri, T, cutter, xy, spacing=0.03)


@pytest.mark.parametrize("name", sorted(CUTTERS))
def test_relief_no_gouge_and_tight(name):
    V, T = ref.relief(41, size=40.0, amplitude=1.5)  # 3200 triangles, 1 mm grid
    rng = np.random.default_rng(7)
    xy = rng.uniform(-2.0, 42.0, (150, 2))
    z, kind = _check(V, T, CUTTERS[name], xy, spacing=0.1)
    assert (kind != 0).sum() > 100


def test_kinds_name_the_contact():
    flat, ball, v = CUTTERS["flat"], CUTTERS["ball"], CUTTERS["v90"]
    # a level square: facet under any cutter
    sq = np.array([[0, 0, 1], [10, 0, 1], [10, 10, 1], [0, 10, 1.0]])
    sq_t = np.array([[0, 1, 2], [0, 2, 3]])
    z, cc, kind = ig.drop_cutter_contacts(ig.Surface(sq, sq_t), ball, [[3.0, 7.0]])
    assert kind[0] == ig.CONTACT_FACET and z[0] == pytest.approx(1.0)
    np.testing.assert_allclose(cc[0], [3, 7, 1])
    # a spike: the ball rests on its tip vertex
    spike = np.array([[0, 0, 0], [4, 0, 0], [2, 3, 0], [2, 1, 5.0]])
    spike_t = np.array([[0, 1, 3], [1, 2, 3], [2, 0, 3]])
    z, cc, kind = ig.drop_cutter_contacts(ig.Surface(spike, spike_t), ball, [[2.5, 1.0]])
    assert kind[0] == ig.CONTACT_VERTEX
    assert z[0] == pytest.approx(5.0 - (3.0 - math.sqrt(9.0 - 0.25)))
    # a level ridge beside the cutter axis: the ball touches the edge
    ridge = np.array([[0, 0, 0], [10, 0, 0], [10, 5, 2], [0, 5, 2], [0, 10, 0], [10, 10, 0.0]])
    ridge_t = np.array([[0, 1, 2], [0, 2, 3], [3, 2, 5], [3, 5, 4]])
    z, cc, kind = ig.drop_cutter_contacts(ig.Surface(ridge, ridge_t), ball, [[5.0, 6.0]])
    assert kind[0] == ig.CONTACT_EDGE
    assert z[0] == pytest.approx(2.0 - (3.0 - math.sqrt(9.0 - 1.0)))
    # a flat cutter on a slope: the uphill rim of its bottom, on the facet
    slope = np.array([[0, 0, 0], [20, 0, 10], [20, 20, 10], [0, 20, 0.0]])
    slope_t = np.array([[0, 1, 2], [0, 2, 3]])
    z, cc, kind = ig.drop_cutter_contacts(ig.Surface(slope, slope_t), flat, [[10.0, 10.0]])
    assert kind[0] == ig.CONTACT_FACET
    assert z[0] == pytest.approx(6.5) and cc[0, 0] == pytest.approx(13.0)
    # a V cutter over a wall steeper than its cone: the rim meets the wall's top edge
    wall = np.array([[0, 0, 0], [10, 0, 0], [10, 5, 0], [0, 5, 0], [0, 5, 8], [10, 5, 8],
                     [10, 10, 8], [0, 10, 8.0]])
    wall_t = np.array([[0, 1, 2], [0, 2, 3], [3, 2, 5], [3, 5, 4], [4, 5, 6], [4, 6, 7]])
    z, cc, kind = ig.drop_cutter_contacts(ig.Surface(wall, wall_t), v, [[5.0, 3.0]])
    # nearest wall-top point is 2 mm away: the cone there is 2 mm above the tip
    assert z[0] == pytest.approx(6.0)
    # a 60-degree slope steeper than the 90-degree V's 45-degree cone: the rim
    steep = np.array([[0, 0, 0], [20, 0, 0], [20, 10, 10 * math.sqrt(3)], [0, 10, 10 * math.sqrt(3)]])
    z, cc, kind = ig.drop_cutter_contacts(ig.Surface(steep, slope_t), v, [[10.0, 5.0]])
    assert kind[0] == ig.CONTACT_SHAFT
    assert z[0] == pytest.approx(8 * math.sqrt(3) - 3.0)


def _edge_max_1d(p1, p2, x, y, R, r):
    """Max over the segment within the footprint of z - h(rho), by ternary search (f is concave)."""
    e = (p2 - p1)[:2]
    w = p1[:2] - np.array([x, y])
    A, B, C = e @ e, 2 * (w @ e), w @ w - R * R
    disc = B * B - 4 * A * C
    if disc < 0:
        return -math.inf
    lo = max(0.0, (-B - math.sqrt(disc)) / (2 * A))
    hi = min(1.0, (-B + math.sqrt(disc)) / (2 * A))
    if lo > hi:
        return -math.inf

    def f(s):
        q = p1 + s * (p2 - p1)
        rho = min(math.hypot(q[0] - x, q[1] - y), R)
        return q[2] - float(ref.profile_height("BULL", R, r, 0.0, np.array(rho)))

    for _ in range(200):
        m1, m2 = lo + (hi - lo) / 3, hi - (hi - lo) / 3
        if f(m1) < f(m2):
            lo = m1
        else:
            hi = m2
    return f(0.5 * (lo + hi))


@settings(max_examples=300, deadline=None)
@given(p1=st.tuples(coord, coord, coord), p2=st.tuples(coord, coord, coord),
       slope=st.sampled_from([1.0, 1e-3, 1e-7, 30.0]),
       x=st.floats(-6, 6), y=st.floats(-6, 6), corner=st.floats(0.05, 3.0))
# a nearly level edge whose footprint chord ends at the rim: a tangent bound
# there once pruned the real contact by 2e-8 mm
@example(p1=(0.0, 2.0, -2.75), p2=(3.5, -3.0, -3.0), slope=1e-07, x=2.0, y=-2.0, corner=0.99999)
def test_torus_edge_matches_1d_maximum(p1, p2, slope, x, y, corner):
    """The offset-ellipse edge contact of the bull cutter, checked on a lone edge.

    A thin vertical fin under the edge (its other corner far below) makes
    the edge the only possible contact above the fin's corners."""
    p1, p2 = np.array(p1), np.array(p2)
    p2[2] = p1[2] + slope * (p2[2] - p1[2])
    assume(np.hypot(*(p2 - p1)[:2]) > 1e-3)
    below = 0.5 * (p1 + p2) + np.array([0, 0, -1000.0])
    V = np.array([p1, p2, below])
    cutter = ig.BullCutter(6.0, corner, 20.0)
    z, cc, kind = ig.drop_cutter_contacts(ig.Surface(V, np.array([[0, 1, 2]])), cutter, [[x, y]], floor=-500)
    expect = max(_edge_max_1d(p1, p2, x, y, 3.0, corner),
                 *(p[2] - float(ref.profile_height("BULL", 3.0, corner, 0.0, np.array(min(math.hypot(p[0] - x, p[1] - y), 3.0))))
                   for p in (p1, p2) if math.hypot(p[0] - x, p[1] - y) <= 3.0),
                 -500.0)
    assert z[0] >= expect - 1e-9
    # the fin itself can only hold the cutter lower than its top edge does, except
    # through its lower corner, which is 1000 mm down
    assert z[0] <= expect + 1e-9


def test_same_bits_at_any_thread_count():
    V, T = ref.relief(60, size=50.0)
    rng = np.random.default_rng(3)
    xy = rng.uniform(0, 50, (3000, 2))
    s = ig.Surface(V, T)
    for cutter in CUTTERS.values():
        one = ig.drop_cutter_contacts(s, cutter, xy, threads=1)
        two = ig.drop_cutter_contacts(s, cutter, xy, threads=2)
        five = ig.drop_cutter_contacts(s, cutter, xy, threads=5)
        for a, b, c in zip(one, two, five):
            np.testing.assert_array_equal(a, b)
            np.testing.assert_array_equal(a, c)


def test_floor_and_off_mesh_points():
    V = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0.0]])
    s = ig.Surface(V, np.array([[0, 1, 2]]))
    ball = CUTTERS["ball"]
    xy = np.array([[2.0, 2.0], [50.0, 50.0], [-2.9, 2.0], [-3.1, 2.0]])
    z = ig.drop_cutter(s, ball, xy)
    assert z[0] == 0.0 and z[1] == -np.inf and z[3] == -np.inf
    assert z[2] == pytest.approx(-(3.0 - math.sqrt(9 - 2.9 ** 2)))
    z, cc, kind = ig.drop_cutter_contacts(s, ball, xy, floor=-2.5)
    np.testing.assert_array_equal(kind, [2, 0, 3, 0])
    assert z[1] == -2.5 and z[3] == -2.5
    # a floor above the surface wins everywhere
    z, cc, kind = ig.drop_cutter_contacts(s, ball, xy, floor=0.5)
    assert np.all(z == 0.5) and np.all(kind == 0)
    # no points: empty result
    assert ig.drop_cutter(s, ball, np.empty((0, 2))).shape == (0,)


def test_bad_input_is_named():
    V = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0.0]])
    s = ig.Surface(V, np.array([[0, 1, 2]]))
    ball = CUTTERS["ball"]
    with pytest.raises(ValueError, match="point 1 has a NaN y coordinate"):
        ig.drop_cutter(s, ball, [[0, 0], [1, np.nan]])
    with pytest.raises(ValueError, match="point 0 has an infinite x coordinate"):
        ig.drop_cutter(s, ball, [[np.inf, 0]])
    with pytest.raises(ValueError, match=r"xy must have shape \(N, 2\), got \(3, 3\)"):
        ig.drop_cutter(s, ball, np.zeros((3, 3)))
    with pytest.raises(ValueError, match="floor must be a number or -inf"):
        ig.drop_cutter(s, ball, [[0, 0]], floor=np.nan)
    with pytest.raises(ValueError, match="the surface has no triangles"):
        ig.drop_cutter(ig.Surface(np.empty((0, 3)), np.empty((0, 3), dtype=np.int64)), ball, [[0, 0]])
    degenerate = ig.Surface(np.array([[0, 0, 0], [1, 1, 1], [2, 2, 2.0]]), np.array([[0, 1, 2]]))
    with pytest.raises(ValueError, match=r"no usable triangles \(all 1 are degenerate\)"):
        ig.drop_cutter(degenerate, ball, [[0, 0]])
    with pytest.raises(TypeError):
        ig.drop_cutter(s, "ball", [[0, 0]])


def test_progress_and_cancel():
    V, T = ref.relief(200, size=100.0)
    s = ig.Surface(V, T)
    xy = np.random.default_rng(1).uniform(0, 100, (40000, 2))
    seen = []
    z = ig.drop_cutter(s, CUTTERS["ball"], xy, progress=lambda f: seen.append(f) or True)
    assert seen and seen[-1] == 1.0 and all(0 <= f <= 1 for f in seen)
    assert np.array_equal(seen, sorted(seen))
    np.testing.assert_array_equal(z, ig.drop_cutter(s, CUTTERS["ball"], xy))
    # a long call (many seconds if it ran through) stops at the first progress report
    many = np.random.default_rng(2).uniform(0, 100, (2_000_000, 2))
    with pytest.raises(ig.Cancelled):
        ig.drop_cutter(s, CUTTERS["bull"], many, progress=lambda f: False)
    token = ig.CancelToken()
    token.cancel()
    with pytest.raises(ig.Cancelled):
        ig.drop_cutter(s, CUTTERS["bull"], many, cancel=token)


def test_suzanne_no_gouge_and_tight():
    with np.load(FIXTURES / "suzanne.npz") as data:
        V, T = data["vertices"], data["triangles"]
    rng = np.random.default_rng(11)
    xy = rng.uniform([-30, -22], [30, 22], (120, 2))
    for name in ("ball", "bull", "v30", "flat", "taper5"):
        _check(V, T, CUTTERS[name], xy, spacing=0.1)


def test_translation_far_from_the_origin():
    """Moving mesh and points by (1e4, -2e4, 100) mm moves the result by 100 mm, to rounding."""
    V, T = ref.relief(41, size=40.0, amplitude=1.5)
    xy = np.random.default_rng(3).uniform(-2, 42, (1000, 2))
    off = np.array([1e4, -2e4, 100.0])
    for cutter in CUTTERS.values():
        z0 = ig.drop_cutter(ig.Surface(V, T), cutter, xy, floor=-50.0)
        z1 = ig.drop_cutter(ig.Surface(V + off, T), cutter, xy + off[:2], floor=50.0)
        np.testing.assert_allclose(z1 - 100.0, z0, rtol=0, atol=1e-9)


# ---- the tapered ball nose against an independent maximisation ----

def _check_exact(V, T, cutter, xy, floor=-1e3):
    """The drop height agrees to 1e-6 mm with the brute-force concave maximisation."""
    z = ig.drop_cutter(ig.Surface(V, T), cutter, xy, floor=floor)
    expect = ref.exact_drop_height(cutter, V, T, xy, floor=floor)
    # the nested searches can stop short where f is steep at the footprint's rim
    # (a steep triangle under the rim): search those points again, narrower
    again = np.flatnonzero(np.abs(z - expect) > 1e-6)
    if len(again):
        expect[again] = ref.exact_drop_height(cutter, V, T, xy[again], floor=floor, iterations=96)
    diff = z - expect
    worst = int(np.argmax(np.abs(diff)))
    assert np.abs(diff).max() <= 1e-6, f"{cutter}: off by {diff[worst]:.3g} mm at {xy[worst]}"
    return z


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tris=st.lists(triangles(), min_size=12, max_size=12), cutter=_tapered_strategy(),
       seed=st.integers(0, 2**31))
def test_tapered_random_triangles_match_exact_maximum(tris, cutter, seed):
    """Each example: 12 random triangles, 100 mm apart so that each location
    sees one of them, checked in one batch (the reference is vectorised)."""
    rng = np.random.default_rng(seed)
    V, xy = [], []
    for k, tri in enumerate(tris):
        shift = np.array([100.0 * k, 0.0, 0.0])
        V.append(tri + shift)
        pts = np.concatenate([rng.uniform(-5 - cutter.radius, 5 + cutter.radius, (12, 2)), tri[:, :2] + 1e-3])
        xy.append(pts + shift[:2])
    V = np.concatenate(V)
    T = np.arange(len(V)).reshape(-1, 3)
    keep = np.array([ig.Surface(V[t], np.array([[0, 1, 2]])).triangle_count == 1 for t in T])
    assume(keep.any())
    _check_exact(V, T[keep], cutter, np.concatenate(xy))


@pytest.mark.parametrize("tip, taper", [(0.25, 3.0), (0.5, 10.0), (1.0, 30.0)])
def test_tapered_relief_matches_exact_maximum(tip, taper):
    V, T = ref.relief(41, size=40.0, amplitude=1.5)
    xy = np.random.default_rng(17).uniform(-2.0, 42.0, (40, 2))
    cutter = ig.TaperedBallCutter(6.35, tip, taper, 30.0)  # a 1/4" shank relief bit
    _check_exact(V, T, cutter, xy)
    _check(V, T, cutter, xy, spacing=0.1)


def test_tapered_suzanne_matches_exact_maximum():
    with np.load(FIXTURES / "suzanne.npz") as data:
        V, T = data["vertices"], data["triangles"]
    xy = np.random.default_rng(19).uniform([-30, -22], [30, 22], (40, 2))
    _check_exact(V, T, ig.TaperedBallCutter(4.0, 0.4, 8.0, 20.0), xy, floor=-30.0)


def test_tapered_contacts_by_hand():
    """Ball, flank and rim contacts where the height is known in closed form."""
    r, taper, R = 0.5, math.radians(10.0), 3.0
    cutter = ig.TaperedBallCutter(2 * R, r, 10.0, 20.0)
    apex = r - r / math.sin(taper)  # the flank's line meets the axis here
    # a 20-degree slope: gentler than the 80-degree flank, so the tip ball touches it
    # where its normal is the facet's: the tip sits r (1 / cos(slope) - 1) above the plane
    slope = math.radians(20.0)
    plane = np.array([[-20, -20, -20 * math.tan(slope)], [20, -20, 20 * math.tan(slope)],
                      [20, 20, 20 * math.tan(slope)], [-20, 20, -20 * math.tan(slope)]])
    quad = np.array([[0, 1, 2], [0, 2, 3]])
    z, cc, kind = ig.drop_cutter_contacts(ig.Surface(plane, quad), cutter, [[1.0, 2.0]])
    assert kind[0] == ig.CONTACT_FACET
    assert z[0] == pytest.approx(math.tan(slope) + r * (1 / math.cos(slope) - 1), abs=1e-12)
    assert cc[0, 0] == pytest.approx(1.0 + r * math.sin(slope), abs=1e-12)
    # an 85-degree slope: steeper than the flank, so the rim at R touches it uphill
    steep = math.radians(85.0)
    plane[:, 2] = plane[:, 0] * math.tan(steep)
    z, cc, kind = ig.drop_cutter_contacts(ig.Surface(plane, quad), cutter, [[1.0, 2.0]])
    assert kind[0] == ig.CONTACT_SHAFT
    top = float(ref.profile_height("TAPERED", R, r, taper, np.array(R)))
    assert z[0] == pytest.approx((1.0 + R) * math.tan(steep) - top, rel=1e-12)
    # a knife-edge ridge (walls far steeper than the flank) 2 mm beside the axis:
    # the flank touches its level top edge at rho = 2
    ridge = np.array([[-10, 1.99, -10], [10, 1.99, -10], [10, 2, 1], [-10, 2, 1.0], [-10, 2.01, -10], [10, 2.01, -10]])
    ridge_t = np.array([[0, 1, 2], [0, 2, 3], [3, 2, 5], [3, 5, 4]])
    z, cc, kind = ig.drop_cutter_contacts(ig.Surface(ridge, ridge_t), cutter, [[0.0, 0.0]])
    assert kind[0] == ig.CONTACT_EDGE
    assert z[0] == pytest.approx(1.0 - (apex + 2.0 / math.tan(taper)), abs=1e-12)
    # the same edge 0.2 mm beside the axis: the tip ball touches it
    z, cc, kind = ig.drop_cutter_contacts(ig.Surface(ridge, ridge_t), cutter, [[0.0, 1.8]])
    assert kind[0] == ig.CONTACT_EDGE
    assert z[0] == pytest.approx(1.0 - (r - math.sqrt(r * r - 0.04)), abs=1e-12)


def test_tapered_cutter_parameters_are_checked():
    c = ig.TaperedBallCutter(6.35, 0.25, 5.0, 30.0)
    assert (c.kind, c.diameter, c.tip_radius, c.corner_radius, c.taper_angle, c.angle, c.length) == \
        ("TAPERED", 6.35, 0.25, 0.25, pytest.approx(5.0), pytest.approx(10.0), 30.0)
    assert c.profile_height(0.0) == 0.0
    assert c.profile_height(3.175) == pytest.approx(
        float(ref.profile_height("TAPERED", 3.175, 0.25, math.radians(5.0), np.array(3.175))), abs=1e-12)
    for args, message in [((6.0, 0.0, 5.0, 20.0), "tip radius must be a positive number"),
                          ((6.0, -1.0, 5.0, 20.0), "tip radius must be a positive number"),
                          ((0.5, 0.25, 5.0, 20.0), r"diameter 0.5 mm .* larger than the tip diameter 0.5 mm"),
                          ((6.0, 0.25, 0.0, 20.0), "taper angle per side must be between 0 and 90"),
                          ((6.0, 0.25, 90.0, 20.0), "taper angle per side must be between 0 and 90"),
                          ((6.0, 0.25, math.nan, 20.0), "taper angle per side"),
                          ((math.inf, 0.25, 5.0, 20.0), "diameter must be a positive number"),
                          ((6.0, 0.25, 5.0, 0.0), "cutting length must be a positive number")]:
        with pytest.raises(ValueError, match="TaperedBallCutter: " + message):
            ig.TaperedBallCutter(*args)
