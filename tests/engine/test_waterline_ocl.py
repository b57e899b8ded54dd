"""Waterline on closed meshes (Suzanne, a torus) and side by side with opencamlib.

Ours is judged by drop-cutter (see test_waterline.py): loops closed, simple and
disjoint; at every loop point the cutter touches (drop height >= z just inside
the loop; on a closed mesh a loop point can sit at a cliff where the height
jumps, so "equal to z" only holds on heightfields) and just outside it does
not cut in; and on a sample grid away from the loops the drop height is above z
exactly inside them.

opencamlib (PyPI opencamlib 2023.1.11) Waterline and AdaptiveWaterline on the
same mesh and sampling: same loop count (loops larger than 1 mm^2) and a
Hausdorff distance (points of one set to the polylines of the other, both
ways) within 0.75 x sampling: ocl's points are only on its fibers, so its
chords cut corners by up to about half a fiber spacing.

Where ocl is wrong (or answers another question) the test says so:
- ocl's cutters end at their `length`: above it there is nothing, so under an
  overhang higher than the length ocl finds room for the cutter inside the
  closed head of Suzanne (loops where the drop-cutter height is more than the
  length above z: the shaft would have to pass through the head). Our cutter
  has a shaft without end (as in drop-cutter), so we pass ocl a length of
  500 mm for the comparisons and show the difference separately.
- with the short cutter ocl's Weave also returns "loops" of one or two points
  near the bottom of Suzanne (the push-cutter inconsistencies the ocl author
  describes in Heeks/heekscnc-old issue 14); ours never does.
- ocl misses loops smaller than its fiber spacing (tiny holes of a few
  hundredths of a mm our refinement finds); those are left out of the count.
- ocl's BallConeCutter (the tapered ball nose) waterline puts loop points
  where nothing is under the cutter or where the model is far inside it, so
  the tapered cutter on Suzanne is judged by drop-cutter alone.
"""
from __future__ import annotations

import math
from pathlib import Path
import sys

import numpy as np
import pytest

import intaglio_native as ig

ocl = pytest.importorskip("opencamlib")
shapely = pytest.importorskip("shapely")
from shapely.geometry import LinearRing, MultiLineString, Polygon  # noqa: E402

SAMPLING = 0.5


sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fixtures"))
from meshes import torus_mesh  # noqa: E402
from dropcutter_reference import on_mesh  # noqa: E402
from ocl_peer import stl_of  # noqa: E402


def suzanne_mesh(scale: float = 20.0):
    bpy = pytest.importorskip("bpy")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.mesh.primitive_monkey_add(size=2)
    mesh = bpy.context.object.data
    mesh.calc_loop_triangles()
    V = np.array([v.co[:] for v in mesh.vertices], float) * scale
    T = np.array([t.vertices[:] for t in mesh.loop_triangles], np.int64)
    return V, T


@pytest.fixture(scope="module")
def suzanne():
    V, T = suzanne_mesh()
    return V, T, ig.Surface(V, T), stl_of(V, T)


@pytest.fixture(scope="module")
def tilted_torus():
    V, T = torus_mesh(nu=64, nv=32, tilt=0.5)
    return V, T, ig.Surface(V, T), stl_of(V, T)


def pair(kind: str, ocl_length: float = 500.0):
    if kind == "flat":
        return ig.FlatCutter(4.0, 20.0), ocl.CylCutter(4.0, ocl_length)
    if kind == "ball":
        return ig.BallCutter(4.0, 20.0), ocl.BallCutter(4.0, ocl_length)
    if kind == "bull":
        return ig.BullCutter(4.0, 1.0, 20.0), ocl.BullCutter(4.0, 1.0, ocl_length)
    if kind == "tapered":  # ocl's BallConeCutter has a shaft of its own length (20 mm above the flank)
        return ig.TaperedBallCutter(4.0, 0.5, 15.0, 20.0), ocl.BallConeCutter(1.0, 4.0, math.radians(15.0))
    return ig.VCutter(4.0, 90.0, 20.0), ocl.ConeCutter(4.0, math.radians(45.0), ocl_length)


def ocl_waterline(stl, cutter, z, sampling, adaptive=False):
    w = ocl.AdaptiveWaterline() if adaptive else ocl.Waterline()
    w.setSTL(stl)
    w.setCutter(cutter)
    w.setZ(z)
    w.setSampling(sampling)
    if adaptive:
        w.setMinSampling(sampling / 8)
    w.setThreads(2)
    w.run()
    return [np.array([[p.x, p.y, p.z] for p in loop]) for loop in w.getLoops()]


def check_simple(loops):
    rings = [LinearRing(L[:, :2]) for L in loops]
    for L, r in zip(loops, rings):
        assert len(L) >= 3 and not np.array_equal(L[0], L[-1])
        assert r.is_simple
    for i in range(len(rings)):
        for j in range(i + 1, len(rings)):
            assert not rings[i].intersects(rings[j])


def check_touching(surface, cutter, loops, z, step=1e-6):
    """Just inside each loop point (left of the loop) the cutter reaches z; just outside it is clear."""
    for L in loops:
        P = L[:, :2]
        tangent = np.roll(P, -1, axis=0) - np.roll(P, 1, axis=0)
        tangent /= np.linalg.norm(tangent, axis=1)[:, None]
        left = np.c_[-tangent[:, 1], tangent[:, 0]]
        h_in = ig.drop_cutter(surface, cutter, P + step * left)
        h_out = ig.drop_cutter(surface, cutter, P - step * left)
        assert np.all(h_in >= z - 1e-5), f"the cutter does not reach z inside the loop: {np.min(h_in - z)}"
        assert np.all(h_out <= z + 1e-5), f"the cutter cuts in outside the loop: {np.max(h_out - z)}"


def judge_region(surface, cutter, loops, z, lo, hi, step=0.41, band=0.05):
    X, Y = np.meshgrid(np.arange(lo[0], hi[0], step), np.arange(lo[1], hi[1], step))
    P = np.c_[X.ravel(), Y.ravel()]
    h = ig.drop_cutter(surface, cutter, P)
    count = np.zeros(len(P), int)
    for L in loops:
        count += shapely.contains_xy(Polygon(L[:, :2]), P[:, 0], P[:, 1])
    inside = count % 2 == 1
    far = np.ones(len(P), bool)
    if loops:
        lines = MultiLineString([np.vstack([L[:, :2], L[:1, :2]]) for L in loops])
        far = shapely.distance(lines, shapely.points(P)) > band
    assert not np.any(far & inside & (h <= z))
    assert not np.any(far & ~inside & (h > z))


def hausdorff(A, B):
    la = MultiLineString([np.vstack([L[:, :2], L[:1, :2]]) for L in A])
    lb = MultiLineString([np.vstack([L[:, :2], L[:1, :2]]) for L in B])
    a = np.concatenate(A)[:, :2]
    b = np.concatenate(B)[:, :2]
    return float(shapely.distance(lb, shapely.points(a)).max()), float(shapely.distance(la, shapely.points(b)).max())


def big(loops, area=1.0):
    return [L for L in loops if len(L) >= 3 and Polygon(L[:, :2]).area > area]


@pytest.mark.parametrize("kind", ["flat", "ball", "bull", "v"])
def test_suzanne_against_drop_cutter_and_ocl(suzanne, kind):
    V, T, surface, stl = suzanne
    ours_cutter, ocl_cutter = pair(kind)
    lo, hi = V.min(axis=0), V.max(axis=0)
    for z in np.linspace(lo[2] + 0.5, hi[2] - 0.5, 4):
        loops = ig.waterline(surface, ours_cutter, float(z), SAMPLING, 0.01, threads=2)
        assert loops
        check_simple(loops)
        check_touching(surface, ours_cutter, loops, z)
        judge_region(surface, ours_cutter, loops, z, lo[:2] - 3, hi[:2] + 3)
        theirs = ocl_waterline(stl, ocl_cutter, float(z), SAMPLING)
        assert len(big(loops)) == len(big(theirs))
        h_ours, h_theirs = hausdorff(loops, theirs)
        assert h_ours < 0.75 * SAMPLING and h_theirs < 0.75 * SAMPLING, (z, h_ours, h_theirs)


def test_suzanne_tapered_judged_by_drop_cutter(suzanne):
    """The tapered ball nose on Suzanne, judged by drop-cutter alone: ocl's BallConeCutter
    waterline is not a peer (see the next test)."""
    V, T, surface, stl = suzanne
    cutter, _ = pair("tapered")
    lo, hi = V.min(axis=0), V.max(axis=0)
    for z in np.linspace(lo[2] + 0.5, hi[2] - 0.5, 4):
        loops = ig.waterline(surface, cutter, float(z), SAMPLING, 0.01, threads=2)
        assert loops
        check_simple(loops)
        check_touching(surface, cutter, loops, z)
        judge_region(surface, cutter, loops, z, lo[:2] - 3, hi[:2] + 3)


def test_ocl_ball_cone_waterline_is_off_the_contour(suzanne):
    """ocl's Waterline with a BallConeCutter puts loop points where the cutter does not touch
    the model at the level: our drop-cutter (exact, test_dropcutter*.py) finds nothing at all
    under some of them, and at others a point of the mesh more than 1 mm above the cutter
    (a gouge: the contact point is on the mesh, test_dropcutter.py checks that)."""
    V, T, surface, stl = suzanne
    ours, theirs = pair("tapered")
    z = float(V[:, 2].min() + 0.5 + (V[:, 2].max() - V[:, 2].min() - 1.0) / 3)
    P = np.concatenate(ocl_waterline(stl, theirs, z, SAMPLING))[:, :2]
    h, cc, kind = ig.drop_cutter_contacts(surface, ours, P)
    assert np.any(kind == 0)  # nothing under the cutter there
    inside = h > z + 1.0
    assert np.any(inside)
    assert np.all(on_mesh(V, T, cc[inside], tol=1e-7))
    # our own loops at that level do touch (the judge above)
    check_touching(surface, ours, ig.waterline(surface, ours, z, SAMPLING, 0.01, threads=2), z)


@pytest.mark.parametrize("kind", ["flat", "ball", "bull", "v"])
def test_tilted_torus_against_ocl(tilted_torus, kind):
    V, T, surface, stl = tilted_torus
    ours_cutter, ocl_cutter = pair(kind)
    lo, hi = V.min(axis=0), V.max(axis=0)
    for z in (lo[2] + 0.6, 4.0):
        loops = ig.waterline(surface, ours_cutter, float(z), SAMPLING, 0.01, threads=2)
        check_simple(loops)
        check_touching(surface, ours_cutter, loops, z)
        theirs = ocl_waterline(stl, ocl_cutter, float(z), SAMPLING)
        assert len(big(loops)) == len(big(theirs)) >= 1
        h_ours, h_theirs = hausdorff(loops, theirs)
        assert h_ours < 0.75 * SAMPLING and h_theirs < 0.75 * SAMPLING, (z, h_ours, h_theirs)
    judge_region(surface, ours_cutter, loops, z, lo[:2] - 3, hi[:2] + 3)


def compare_adaptive(V, T, kind, levels, sampling):
    surface, stl = ig.Surface(V, T), stl_of(V, T)
    ours_cutter, ocl_cutter = pair(kind)
    for z in levels:
        loops = ig.waterline(surface, ours_cutter, z, sampling, 0.01, threads=2)
        theirs = ocl_waterline(stl, ocl_cutter, z, sampling, adaptive=True)
        check_simple(loops)
        assert len(big(loops)) == len(big(theirs))
        h_ours, h_theirs = hausdorff(loops, theirs)
        # AdaptiveWaterline refines its fibers down to sampling / 8
        assert h_ours < 0.5 * sampling and h_theirs < 0.5 * sampling, (z, h_ours, h_theirs)


def test_torus_against_ocl_adaptive_small():
    V, T = torus_mesh(nu=32, nv=16, tilt=0.5)
    compare_adaptive(V, T, "ball", (-2.0, 4.0), 1.5)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["flat", "ball", "bull", "v"])
def test_tilted_torus_against_ocl_adaptive(kind):
    V, T = torus_mesh(nu=64, nv=32, tilt=0.5)
    compare_adaptive(V, T, kind, (-6.0, -2.0, 4.0, 8.0), 1.0)


def test_level_torus_matches_the_exact_circles():
    """A ball cutter on a torus lying flat: the gouge region at z is the ring
    |rho - major| < w with w = sqrt((minor + R)^2 - (z + R)^2), so the loops are two circles."""
    major, minor, R = 15.0, 5.0, 2.0
    V, T = torus_mesh(major, minor, nu=192, nv=96)
    surface = ig.Surface(V, T)
    cutter = ig.BallCutter(2 * R, 20.0)
    for z in (-1.0, 1.0, 3.0):
        loops = ig.waterline(surface, cutter, z, 0.5, 0.005, threads=2)
        assert len(loops) == 2
        check_simple(loops)
        w = math.sqrt((minor + R) ** 2 - (z + R) ** 2)
        outer, inner = sorted(loops, key=lambda L: -Polygon(L[:, :2]).area)
        assert LinearRing(outer[:, :2]).is_ccw and not LinearRing(inner[:, :2]).is_ccw
        # mesh facets lie inside the exact torus by up to ~0.01 mm here
        assert np.abs(np.hypot(outer[:, 0], outer[:, 1]) - (major + w)).max() < 0.02
        assert np.abs(np.hypot(inner[:, 0], inner[:, 1]) - (major - w)).max() < 0.02


def test_ocl_short_cutter_finds_room_inside_suzanne(suzanne):
    """ocl's cutter ends at its length; ours has a shaft without end (as drop-cutter)."""
    V, T, surface, stl = suzanne
    ours_cutter, _ = pair("ball")
    z = -6.4
    theirs = ocl_waterline(stl, ocl.BallCutter(4.0, 20.0), z, SAMPLING)
    ours = ig.waterline(surface, ours_cutter, z, SAMPLING, 0.01)
    assert len(big(ours)) == 1
    assert len(theirs) > 1
    outer = max(theirs, key=lambda L: Polygon(L[:, :2]).area if len(L) >= 3 else 0)
    extra = np.concatenate([L for L in theirs if L is not outer])
    # every point of ocl's extra loops is under the head, more than the cutter length above z:
    # reaching it would take the shaft through the head
    h = ig.drop_cutter(surface, ours_cutter, extra[:, :2])
    assert np.all(h > z + 20.0 - 1e-6)
    check_simple(ours)


def test_ocl_short_cutter_returns_fragments_near_the_bottom(suzanne):
    V, T, surface, stl = suzanne
    z = float(V[:, 2].min() + 0.5)
    theirs = ocl_waterline(stl, ocl.BallCutter(4.0, 20.0), z, SAMPLING)
    fragments = [L for L in theirs if len(L) < 3]
    ours = ig.waterline(surface, ig.BallCutter(4.0, 20.0), z, SAMPLING, 0.01)
    # ocl (2023.1.11) answers with degenerate "loops" of one or two points here
    assert len(fragments) > 0
    assert all(len(L) >= 3 for L in ours)
    check_simple(ours)


def test_suzanne_same_bits_any_thread_count(suzanne):
    V, T, surface, stl = suzanne
    for kind in ("ball", "bull"):
        c, _ = pair(kind)
        a = ig.waterline(surface, c, 2.0, SAMPLING, 0.01, threads=1)
        b = ig.waterline(surface, c, 2.0, SAMPLING, 0.01, threads=2)
        assert len(a) == len(b) and all(x.tobytes() == y.tobytes() for x, y in zip(a, b))
