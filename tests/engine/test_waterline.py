"""intaglio_native.waterline and waterline_fiber, judged independently by drop-cutter.

The cutter with its tip at z cuts into the surface exactly where the
drop-cutter height is above z (both use the same cutter model: the profile and
a cylinder above it), so drop_cutter is the judge:

- push-cutter (waterline_fiber): at interval ends the drop height is z (the
  cutter touches), just outside it is below z, and along the whole fiber the
  drop height is above z only inside the intervals;
- loops: every loop point lies on a fiber, so its drop height is z to 1e-6 mm
  on a heightfield; and on a grid of sample points, away from a band around
  the loops, the drop height is above z exactly inside the loops (even-odd);
- loops are closed (first point not repeated), simple and pairwise disjoint
  (shapely), on heightfields, Suzanne and a closed torus (see
  test_waterline_ocl.py for the last two and the comparison with opencamlib).

The heightfields are on an integer grid and the fibers at sampling 0.5 mm land
on multiples of 0.5, so fibers run through vertices and along edges.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import intaglio_native as ig

shapely = pytest.importorskip("shapely")
from shapely.geometry import LinearRing, MultiLineString, Polygon  # noqa: E402

CUTTERS = {
    "flat": lambda: ig.FlatCutter(6.0, 20.0),
    "ball": lambda: ig.BallCutter(6.0, 20.0),
    "bull": lambda: ig.BullCutter(6.0, 1.0, 20.0),
    "v": lambda: ig.VCutter(6.0, 90.0, 20.0),
    # a relief bit (its flank reaches above every level here) and a stubby one
    # whose flank ends at 4.2 mm, so the shank's band is pushed too
    "tapered": lambda: ig.TaperedBallCutter(6.0, 0.5, 10.0, 20.0),
    "tapered30": lambda: ig.TaperedBallCutter(6.0, 1.0, 30.0, 20.0),
}


# ---------------------------------------------------------------- meshes

def grid_mesh(Z: np.ndarray, spacing: float = 1.0, origin=(0.0, 0.0)):
    ny, nx = Z.shape
    x = origin[0] + spacing * np.arange(nx)
    y = origin[1] + spacing * np.arange(ny)
    X, Y = np.meshgrid(x, y)
    V = np.c_[X.ravel(), Y.ravel(), Z.ravel()].astype(np.float64)
    a = (np.arange(ny - 1)[:, None] * nx + np.arange(nx - 1)[None, :]).ravel()
    T = np.concatenate([np.c_[a, a + 1, a + nx + 1], np.c_[a, a + nx + 1, a + nx]])
    return V, T.astype(np.int64)


def bumps(n: int = 31, seed: int = 3):
    """Smooth hills on a level base at 0 (every test level is above the border)."""
    rng = np.random.default_rng(seed)
    g = np.arange(n, dtype=float)
    X, Y = np.meshgrid(g, g)
    Z = np.zeros_like(X)
    for _ in range(6):
        cx, cy = rng.uniform(6, n - 7, 2)
        h, w = rng.uniform(2, 6), rng.uniform(6, 20)
        Z += h * np.exp(-((X - cx) ** 2 + (Y - cy) ** 2) / w)
    Z[0, :] = Z[-1, :] = Z[:, 0] = Z[:, -1] = 0.0
    return grid_mesh(Z)


def box_mesh(lo, hi):
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    V = np.array([[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
                  [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]], float)
    T = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                  [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]])
    return V, T


# ---------------------------------------------------------------- judges

def check_loops_simple(loops):
    """Closed, simple, pairwise disjoint."""
    rings = []
    for L in loops:
        assert L.ndim == 2 and L.shape[1] == 3 and len(L) >= 3
        assert not np.array_equal(L[0], L[-1]), "first point must not be repeated"
        ring = LinearRing(L[:, :2])
        assert ring.is_simple, "loop self-intersects"
        rings.append(ring)
    for i in range(len(rings)):
        for j in range(i + 1, len(rings)):
            assert not rings[i].intersects(rings[j]), f"loops {i} and {j} cross or touch"


def inside_even_odd(loops, P):
    count = np.zeros(len(P), int)
    for L in loops:
        count += shapely.contains_xy(Polygon(L[:, :2]), P[:, 0], P[:, 1])
    return count % 2 == 1


def judge_region(surface, cutter, loops, z, lo, hi, step=0.37, band=0.05, height_band=0.0):
    """Grid points away from the loops (farther than band in XY, and when height_band is given,
    with a drop height farther than that from z): drop height > z iff inside an odd number of loops."""
    g0 = np.arange(lo[0], hi[0], step)
    g1 = np.arange(lo[1], hi[1], step)
    X, Y = np.meshgrid(g0, g1)
    P = np.c_[X.ravel(), Y.ravel()]
    h = ig.drop_cutter(surface, cutter, P)
    if loops:
        lines = MultiLineString([np.vstack([L[:, :2], L[:1, :2]]) for L in loops])
        far = shapely.distance(lines, shapely.points(P)) > band
    else:
        far = np.ones(len(P), bool)
    far &= np.abs(h - z) >= height_band
    inside = inside_even_odd(loops, P)
    wrong_in = far & inside & (h <= z)
    wrong_out = far & ~inside & (h > z)
    assert not wrong_in.any(), f"{wrong_in.sum()} points inside loops do not gouge, e.g. {P[wrong_in][:3]}"
    assert not wrong_out.any(), f"{wrong_out.sum()} points outside loops gouge, e.g. {P[wrong_out][:3]}"
    return far.sum()


def check_orientation(loops):
    """Outer loops counter-clockwise around the gouge region."""
    for L in loops:
        area = Polygon(L[:, :2]).area
        assert area > 0
    # a point just to the left of each loop's first segment gouges: tested in the region judge;
    # here: the largest loop of a single hill runs counter-clockwise
    big = max(loops, key=lambda L: Polygon(L[:, :2]).area)
    assert LinearRing(big[:, :2]).is_ccw


# ---------------------------------------------------------------- push-cutter

def fiber_judge(surface, cutter, z, axis, coord, span):
    iv = ig.waterline_fiber(surface, cutter, z, axis, coord)
    assert iv.ndim == 2 and iv.shape[1] == 2
    if len(iv):
        assert np.all(iv[:, 1] > iv[:, 0])
        assert np.all(iv[1:, 0] > iv[:-1, 1]), "intervals must be sorted and disjoint"

    def xy(t):
        t = np.atleast_1d(np.asarray(t, float))
        c = np.full_like(t, coord)
        return np.c_[t, c] if axis == "X" else np.c_[c, t]

    for lo, hi in iv:
        # (1e-7 inside: drop-cutter counts a contact at exactly the cutter radius as no contact)
        h_ends = ig.drop_cutter(surface, cutter, xy([lo + 1e-7, hi - 1e-7]))
        assert np.all(h_ends >= z - 1e-6), f"interval end does not touch: {h_ends - z}"
        h_out = ig.drop_cutter(surface, cutter, xy([lo - 1e-6, hi + 1e-6]))
        assert np.all(h_out < z + 1e-9), f"just outside an interval the cutter still cuts in: {h_out - z}"
    t = np.linspace(span[0], span[1], 1501)
    h, cc, _ = ig.drop_cutter_contacts(surface, cutter, xy(t))
    inside = np.zeros(len(t), bool)
    # a fiber exactly one radius from a vertex or edge grazes it: whether that counts is a
    # matter of rounding in either judge or judged, so such samples are not judged
    reach = np.hypot(cc[:, 0] - xy(t)[:, 0], cc[:, 1] - xy(t)[:, 1])
    near = np.abs(reach - cutter.radius) < 1e-9
    for lo, hi in iv:
        inside |= (t >= lo) & (t <= hi)
        near |= (np.abs(t - lo) < 1e-7) | (np.abs(t - hi) < 1e-7)
    assert not np.any(~near & inside & (h < z - 1e-7)), "interval covers positions that do not cut in"
    assert not np.any(~near & ~inside & (h > z + 1e-7)), "a cutting position is missing from the intervals"
    return iv


triangle_strategy = st.lists(
    st.tuples(st.floats(-5, 5), st.floats(-5, 5), st.floats(-3, 3)), min_size=3, max_size=3)


@pytest.mark.parametrize("kind", list(CUTTERS))
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tri=triangle_strategy, coord=st.floats(-6, 6), z=st.floats(-3, 3), axis=st.sampled_from(["X", "Y"]))
def test_push_cutter_single_triangle(kind, tri, coord, z, axis):
    V = np.array(tri, float)
    n = np.cross(V[1] - V[0], V[2] - V[0])
    if np.linalg.norm(n) < 1e-3:
        return  # degenerate: the Surface skips it
    s = ig.Surface(V, np.array([[0, 1, 2]]))
    fiber_judge(s, CUTTERS[kind](), z, axis, coord, (-10.0, 10.0))


@pytest.mark.parametrize("kind", list(CUTTERS))
def test_push_cutter_special_triangles(kind):
    """Vertical facet, level facet, edges parallel to the fiber, vertex on the fiber, facet at exactly z."""
    c = CUTTERS[kind]()
    cases = [
        np.array([[0, 0, 0], [4, 0, 0], [2, 0, 3]], float),       # vertical, in the plane y = 0
        np.array([[0, 0, 1], [4, 0, 1], [2, 3, 1]], float),       # level at z = 1
        np.array([[0, 0, 0], [4, 0, 2], [0, 3, 2]], float),
        np.array([[0, 0, 2], [4, 0, 2], [2, 3, -1]], float),      # top edge parallel to X
    ]
    for tri in cases:
        s = ig.Surface(tri, np.array([[0, 1, 2]]))
        for z in (-0.5, 0.0, 0.999, 1.0, 1.5, 2.0, 2.5):
            for axis in ("X", "Y"):
                for coord in (-3.0, -1.0, 0.0, 1e-12, 0.5, 2.0, 3.0, 6.0):
                    fiber_judge(s, c, z, axis, coord, (-10.0, 10.0))


def test_push_cutter_level_facet_at_z_touches_without_cutting():
    tri = np.array([[0, 0, 1], [4, 0, 1], [2, 3, 1]], float)
    s = ig.Surface(tri, np.array([[0, 1, 2]]))
    for c in CUTTERS.values():
        assert len(ig.waterline_fiber(s, c(), 1.0, "X", 1.0)) == 0
        assert len(ig.waterline_fiber(s, c(), 1.0 - 1e-6, "X", 1.0)) == 1


@pytest.mark.parametrize("kind", list(CUTTERS))
def test_push_cutter_on_heightfield_fibers(kind):
    V, T = bumps()
    s = ig.Surface(V, T)
    c = CUTTERS[kind]()
    for z in (0.7, 2.0, 3.3):
        for coord in (7.0, 12.5, 15.25, 20.0):  # 7.0 and 20.0 run along mesh edges through vertices
            fiber_judge(s, c, z, "X", coord, (-5.0, 36.0))
            fiber_judge(s, c, z, "Y", coord, (-5.0, 36.0))


# ---------------------------------------------------------------- loops

@pytest.mark.parametrize("kind", list(CUTTERS))
@pytest.mark.parametrize("z", [0.6, 1.9, 3.1])
def test_loops_on_heightfield(kind, z):
    V, T = bumps()
    s = ig.Surface(V, T)
    c = CUTTERS[kind]()
    loops = ig.waterline(s, c, z, 0.5, 0.01)
    assert loops, "the hills reach above z"
    check_loops_simple(loops)
    pts = np.concatenate(loops)
    assert np.all(pts[:, 2] == z)
    h = ig.drop_cutter(s, c, pts[:, :2])
    assert np.abs(h - z).max() < 1e-6, "a loop point is not where the cutter touches at z"
    judge_region(s, c, loops, z, (-4.0, -4.0), (35.0, 35.0))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), kind=st.sampled_from(list(CUTTERS)), z=st.floats(0.2, 3.8),
       sampling=st.floats(0.25, 1.0), spacing=st.floats(0.7, 2.0))
# the tapered cutters every run, whatever the draw picks
@example(seed=11, kind="tapered", z=1.3, sampling=0.5, spacing=1.0)
@example(seed=12, kind="tapered", z=3.1, sampling=0.3, spacing=0.8)
@example(seed=13, kind="tapered30", z=2.2, sampling=0.7, spacing=1.6)
def test_loops_on_random_rough_terrain(seed, kind, z, sampling, spacing):
    """Random heights on a grid (sharp creases and peaks everywhere): loops closed, simple and
    disjoint, on the contour, and enclosing the gouge region. Features narrower than the finest
    fiber spacing can fall between fibers: the region judge leaves out points within 0.05 mm of a
    loop and points whose drop height is within 0.01 mm (the tolerance) of z."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(5, 12))
    Z = rng.uniform(0, 4, (n, n))
    Z[0, :] = Z[-1, :] = Z[:, 0] = Z[:, -1] = 0.0
    V, T = grid_mesh(Z, spacing)
    s = ig.Surface(V, T)
    c = CUTTERS[kind]()
    loops = ig.waterline(s, c, z, sampling, 0.01)
    check_loops_simple(loops)
    assert ig.waterline_stats(s, c, z, sampling, 0.01)["broken_chains"] == 0
    if loops:
        pts = np.concatenate(loops)
        assert np.abs(ig.drop_cutter(s, c, pts[:, :2]) - z).max() < 1e-6
    hi = V.max(axis=0)[:2] + 4
    judge_region(s, c, loops, z, (-4.0, -4.0), tuple(hi), step=0.29, height_band=0.01)


def test_loop_orientation_single_hill():
    g = np.arange(21, dtype=float)
    X, Y = np.meshgrid(g, g)
    Z = 5 * np.exp(-((X - 10) ** 2 + (Y - 10) ** 2) / 20)
    V, T = grid_mesh(Z)
    s = ig.Surface(V, T)
    loops = ig.waterline(s, ig.BallCutter(4.0, 10.0), 2.0, 0.5, 0.01)
    assert len(loops) == 1
    check_orientation(loops)
    # a hole: a crater (ring-shaped ridge) gives an outer CCW loop and an inner CW loop
    R = np.hypot(X - 10, Y - 10)
    V, T = grid_mesh(5 * np.exp(-((R - 6) ** 2) / 3))
    s = ig.Surface(V, T)
    loops = ig.waterline(s, ig.BallCutter(2.0, 10.0), 2.0, 0.5, 0.01)
    assert len(loops) == 2
    check_loops_simple(loops)
    areas = sorted(((Polygon(L[:, :2]).area, LinearRing(L[:, :2]).is_ccw) for L in loops))
    assert areas[1][1] and not areas[0][1], "outer loop CCW, hole CW"


@pytest.mark.parametrize("kind", ["flat", "bull"])
def test_box_flat_cutter_rounded_rectangle(kind):
    """A box with axis-parallel edges (every edge parallel to a fiber): the loop is the box grown by
    the cutter's reach at that height: radius R for the flat cutter, for the bull R as well above
    its corner radius."""
    V, T = box_mesh((0, 0, 0), (10, 6, 5))
    s = ig.Surface(V, T)
    c = CUTTERS[kind]()
    for z in (0.0 - 1e-9, 2.0, 4.0):
        loops = ig.waterline(s, c, z, 0.5, 0.005)
        assert len(loops) == 1
        check_loops_simple(loops)
        P = loops[0][:, :2]
        dx = np.maximum(np.maximum(-P[:, 0], P[:, 0] - 10), 0)
        dy = np.maximum(np.maximum(-P[:, 1], P[:, 1] - 6), 0)
        dist = np.hypot(dx, dy)
        assert np.abs(dist - 3.0).max() < 1e-6
        area = Polygon(P).area
        exact = 60 + 2 * 3 * (10 + 6) + math.pi * 9
        assert exact - 0.2 < area <= exact + 1e-9  # chords cut the round corners a little
    # tip exactly at the top face: touching, not cutting: no loop; just below: the full loop
    assert ig.waterline(s, c, 5.0, 0.5, 0.01) == []
    assert len(ig.waterline(s, c, 5.0 - 1e-9, 0.5, 0.01)) == 1


@pytest.mark.parametrize("kind", list(CUTTERS))
def test_z_exactly_at_a_flat_terrace(kind):
    """A plateau of many coplanar triangles at exactly z: it neither adds, drops nor corrupts loops."""
    g = np.arange(31, dtype=float)
    X, Y = np.meshgrid(g, g)
    plateau = np.where((np.abs(X - 15) <= 9) & (np.abs(Y - 15) <= 9), 3.0, 0.0)
    hill = 3 * np.maximum(0.0, 1 - ((X - 15) ** 2 + (Y - 15) ** 2) / 16)  # exactly 0 beyond r = 4
    Z = np.where(plateau > 0, 3.0 + hill, 0.0)
    V, T = grid_mesh(Z)
    s = ig.Surface(V, T)
    c = CUTTERS[kind]()
    at = ig.waterline(s, c, 3.0, 0.5, 0.01)
    above = ig.waterline(s, c, 3.0 + 1e-7, 0.5, 0.01)
    below = ig.waterline(s, c, 3.0 - 1e-6, 0.5, 0.01)
    for loops in (at, above, below):
        check_loops_simple(loops)
    assert len(at) == len(above) == 1  # only the hill in the middle
    assert len(below) == 1  # the whole plateau
    assert Polygon(below[0][:, :2]).area > Polygon(at[0][:, :2]).area + 100
    assert abs(Polygon(at[0][:, :2]).area - Polygon(above[0][:, :2]).area) < 0.05
    judge_region(s, c, at, 3.0, (-4.0, -4.0), (35.0, 35.0))


def test_same_result_at_any_thread_count():
    V, T = bumps()
    s = ig.Surface(V, T)
    for c in CUTTERS.values():
        a = ig.waterline(s, c(), 1.9, 0.5, 0.01, threads=1)
        b = ig.waterline(s, c(), 1.9, 0.5, 0.01, threads=2)
        d = ig.waterline(s, c(), 1.9, 0.5, 0.01, threads=5)
        assert len(a) == len(b) == len(d)
        for x, y, w in zip(a, b, d):
            assert x.tobytes() == y.tobytes() == w.tobytes()


def test_refinement_reaches_tolerance():
    """A finer tolerance gives more points and a smaller chord error (distance of the exact contour
    from our chords, measured with extra drop-cutter samples on the chord midpoints)."""
    V, T = bumps()
    s = ig.Surface(V, T)
    c = ig.BallCutter(6.0, 20.0)
    errs = []
    for tol in (0.1, 0.01, 0.002):
        loops = ig.waterline(s, c, 1.9, 1.0, tol)
        n_points = sum(len(L) for L in loops)
        mids = np.concatenate([(L[:, :2] + np.roll(L[:, :2], -1, axis=0)) / 2 for L in loops])
        h = ig.drop_cutter(s, c, mids)
        # the height error at chord midpoints, turned into mm by the local slope (~ up to 1)
        errs.append((n_points, np.abs(h - 1.9).max()))
    assert errs[0][0] < errs[1][0] < errs[2][0]
    assert errs[2][1] < errs[0][1]
    assert errs[2][1] < 0.02


def test_nothing_above_z_and_bad_input():
    V, T = bumps()
    s = ig.Surface(V, T)
    c = ig.BallCutter(6.0, 20.0)
    assert ig.waterline(s, c, 100.0, 0.5) == []
    with pytest.raises(ValueError, match="sampling"):
        ig.waterline(s, c, 1.0, 0.0)
    with pytest.raises(ValueError, match="tolerance"):
        ig.waterline(s, c, 1.0, 0.5, tolerance=-1)
    with pytest.raises(ValueError, match="z must be"):
        ig.waterline(s, c, float("nan"), 0.5)
    with pytest.raises(ValueError, match="fibers"):
        ig.waterline(s, c, 1.0, 1e-6)
    with pytest.raises(ValueError, match="axis"):
        ig.waterline_fiber(s, c, 1.0, "Z", 0.0)


def test_progress_and_cancel():
    V, T = bumps()
    s = ig.Surface(V, T)
    c = ig.BullCutter(6.0, 1.0, 20.0)
    seen = []

    def progress(f):
        seen.append(f)
        return True

    ig.waterline(s, c, 1.9, 0.5, 0.01, progress=progress)
    assert seen and seen[-1] == 1.0 and all(0 <= f <= 1 for f in seen)
    token = ig.CancelToken()
    token.cancel()
    with pytest.raises(ig.Cancelled):
        ig.waterline(s, c, 1.9, 0.2, 0.01, cancel=token)
    with pytest.raises(ig.Cancelled):
        ig.waterline(s, c, 1.9, 0.05, 0.001, progress=lambda f: False)


def test_same_loops_far_from_the_origin():
    """Moving the model far away moves the loops and nothing else (no absolute epsilons that bite)."""
    V, T = bumps()
    base = {k: ig.waterline(ig.Surface(V, T), c(), 1.9, 0.5, 0.01) for k, c in CUTTERS.items()}
    for off in (np.array([1000.3, -2000.7, 50.1]), np.array([-12345.6, 7890.1, -300.2])):
        s = ig.Surface(V + off, T)
        for k, c in CUTTERS.items():
            loops = ig.waterline(s, c(), 1.9 + off[2], 0.5, 0.01)
            assert len(loops) == len(base[k])
            assert sum(len(L) for L in loops) == sum(len(L) for L in base[k])
            check_loops_simple(loops)
            for a, b in zip(sorted(loops, key=len), sorted(base[k], key=len)):
                assert abs(Polygon(a[:, :2]).area - Polygon(b[:, :2]).area) < 1e-6
