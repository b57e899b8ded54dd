"""intaglio_native.Stock: the fast stock-removal simulator.

Checked against peers and invariants, not against itself:
- manifold3d accepts every mesh (NoError) and our own check finds no
  non-manifold edge or vertex;
- the removed volume matches manifold3d's exact boolean simulation
  (cam.simulate.simulate_exact) within 1 %;
- the swept-volume distance matches a brute-force minimum over densely
  sampled cutter positions, and the single-cutter distance matches shapely;
- a flat cutter's channel keeps its sharp corners within a tenth of a cell
  (marching cubes on the same field, printed beside it, cannot);
- simplification at 1e-3 keeps at most a fifth of the triangles;
- a ball raster over a smooth relief: no face over the height field faces
  down (normal z < 0), vertices within the scallops of the model, volume
  within 1 % of manifold3d;
- shallow V grooves (and the other cutters) against manifold3d at 0.1 and
  0.2 mm;
- deviation against a target plane and sphere; bad input, cancel, progress,
  and the same bits at any thread count;
- issue 14: raster finishes of random terrains with every cutter kind, checked
  against a brute-force numpy oracle of the exact swept surface
  (tests/fixtures/swept_surface.py): no face over the terrain facing down, every
  vertex within a tenth of a cell of the surface (narrower-than-a-cell ridges and
  grooves excepted); the demo relief job (bench/bench_demo_stock.py) on a piece in
  the default run, whole when `slow` tests run.
"""
from __future__ import annotations

import math
from collections import defaultdict

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import intaglio_native as ig

m3 = pytest.importorskip("manifold3d")


# ---------------------------------------------------------------- helpers

def manifold_of(V, T):
    mesh = m3.Mesh(vert_properties=np.asarray(V, dtype=np.float32), tri_verts=np.asarray(T, dtype=np.uint32))
    return m3.Manifold(mesh)


def assert_valid_manifold(V, T):
    assert V.dtype == np.float64 and V.ndim == 2 and V.shape[1] == 3
    assert T.dtype == np.int32 and T.ndim == 2 and T.shape[1] == 3
    assert len(T) > 0
    assert T.min() >= 0 and T.max() < len(V)
    man = manifold_of(V, T)
    assert man.status() == m3.Error.NoError, man.status()
    # our own check: every directed edge once, its twin present; one fan per vertex
    e = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])
    key = e[:, 0].astype(np.int64) * len(V) + e[:, 1]
    twin = e[:, 1].astype(np.int64) * len(V) + e[:, 0]
    assert len(np.unique(key)) == len(key), "a directed edge appears twice (non-manifold edge)"
    assert np.isin(twin, key).all(), "an edge without its twin (hole)"
    link = {}
    for a, b, c in T.tolist():
        for v, f, t in ((a, b, c), (b, c, a), (c, a, b)):
            link[(v, f)] = t
    by_vertex = defaultdict(list)
    for (v, f) in link:
        by_vertex[v].append(f)
    for v, starts in by_vertex.items():
        f0 = starts[0]
        f, n = f0, 0
        while True:
            f = link[(v, f)]
            n += 1
            if f == f0 or n > len(starts):
                break
        assert n == len(starts), f"vertex {v} has {len(starts)} incident triangles in more than one fan"
    return man


def mesh_volume(V, T):
    a, b, c = V[T[:, 0]], V[T[:, 1]], V[T[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


CUTTERS = {
    "flat": lambda: ig.FlatCutter(4.0, 12.0),
    "ball": lambda: ig.BallCutter(4.0, 12.0),
    "bull": lambda: ig.BullCutter(4.0, 0.8, 12.0),
    "v": lambda: ig.VCutter(4.0, 70.0, 12.0),
    "tapered": lambda: ig.TaperedBallCutter(4.0, 0.5, 15.0, 12.0),  # flank up to 6.03 mm
}


def tool_for(name):
    from cam.tools import Tool

    return {
        "flat": Tool(kind="FLAT", diameter=4.0, flute_length=12.0),
        "ball": Tool(kind="BALL", diameter=4.0, flute_length=12.0),
        "bull": Tool(kind="BULL", diameter=4.0, corner_radius=0.8, flute_length=12.0),
        "v": Tool(kind="V", diameter=4.0, angle=70.0, flute_length=12.0),
        "tapered": Tool(kind="TAPERED", diameter=4.0, tip_radius=0.5, taper_angle=15.0, flute_length=12.0),
    }[name]


# ---------------------------------------------------------------- the box itself

def test_uncut_stock_is_its_box():
    s = ig.Stock((1, 2, 3), (11, 7, 6), 0.25)
    V, T = s.mesh()
    man = assert_valid_manifold(V, T)
    assert man.volume() == pytest.approx(10 * 5 * 3, rel=1e-5)
    np.testing.assert_allclose(V.min(axis=0), (1, 2, 3), atol=1e-9)
    np.testing.assert_allclose(V.max(axis=0), (11, 7, 6), atol=1e-9)
    # all 8 box corners are mesh vertices (sharp)
    for c in np.array(np.meshgrid([1, 11], [2, 7], [3, 6])).T.reshape(-1, 3):
        assert np.linalg.norm(V - c, axis=1).min() < 1e-9
    assert s.removed_volume() == pytest.approx(0.0, abs=1e-6)


# ---------------------------------------------------------------- the swept-volume distance

def cutter_profile_polygon(c, top=40.0, n=4000):
    """The cutter's meridian region mirrored about the axis, as a shapely polygon."""
    from shapely.geometry import Polygon

    R = c.radius
    if c.kind == "V":
        half = math.radians(c.angle) / 2
        hc = R / math.tan(half)
        right = [(0.0, 0.0), (R, hc), (R, top)]
    elif c.kind == "TAPERED":
        r, taper = c.tip_radius, math.radians(c.taper_angle)
        right = []
        for k in range(n + 1):  # the tip ball up to the flank's tangent point
            phi = (0.5 * math.pi - taper) * k / n
            right.append((r * math.sin(phi), r - r * math.cos(phi)))
        x, z = right[-1]
        right += [(R, z + (R - x) / math.tan(taper)), (R, top)]
    else:
        r = c.corner_radius if c.kind != "FLAT" else 0.0
        flat = R - r
        right = [(0.0, 0.0), (flat, 0.0)]
        for k in range(1, n + 1):
            phi = 0.5 * math.pi * k / n
            right.append((flat + r * math.sin(phi), r - r * math.cos(phi)))
        right.append((R, top))
    left = [(-x, z) for x, z in reversed(right)]
    return Polygon(right + left[:-1])


@pytest.mark.parametrize("name", sorted(CUTTERS))
def test_single_cutter_distance_matches_shapely(name):
    from shapely.geometry import Point

    c = CUTTERS[name]()
    poly = cutter_profile_polygon(c)
    rng = np.random.default_rng(1)
    pts = rng.uniform([-6, -6, -4], [6, 6, 8], size=(300, 3))
    tip = np.array([0.5, -0.25, 1.0])
    d, g = ig.sweep_distance(c, tip, tip, pts)
    q = pts - tip
    rho = np.hypot(q[:, 0], q[:, 1])
    for k in range(len(pts)):
        ref = poly.exterior.distance(Point(rho[k], q[k, 2]))
        if not poly.contains(Point(rho[k], q[k, 2])):
            assert d[k] == pytest.approx(ref, abs=2e-6), (k, pts[k])
        else:
            assert d[k] <= 1e-9
            assert -d[k] <= ref + 2e-6  # depth never overstated
    assert np.allclose(np.linalg.norm(g, axis=1), 1.0)


@settings(max_examples=25, deadline=None)
@given(name=st.sampled_from(sorted(CUTTERS)),
       a=st.tuples(*[st.floats(-3, 3)] * 3), b=st.tuples(*[st.floats(-3, 3)] * 3),
       seed=st.integers(0, 2**31))
# the tapered cutter: a descending diagonal move, a climbing one, a level one
@example(name="tapered", a=(-2.0, 1.0, 2.5), b=(2.5, -1.5, -1.0), seed=5)
@example(name="tapered", a=(1.0, -2.0, -2.0), b=(-1.5, 2.0, 2.9), seed=6)
@example(name="tapered", a=(-3.0, 0.5, 0.0), b=(3.0, 0.7, 0.0), seed=7)
def test_sweep_distance_is_minimum_over_positions(name, a, b, seed):
    c = CUTTERS[name]()
    a, b = np.array(a), np.array(b)
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-8, 8, size=(60, 3))
    d, _ = ig.sweep_distance(c, a, b, pts)
    ts = np.linspace(0, 1, 1501)
    brute = np.full(len(pts), np.inf)
    for t in ts:
        tip = a + t * (b - a)
        dt, _ = ig.sweep_distance(c, tip, tip, pts)
        brute = np.minimum(brute, dt)
    step = np.linalg.norm(b - a) / (len(ts) - 1)
    # never above the sampled minimum, and below it by at most the sampling gap
    assert (d <= brute + 1e-9).all()
    assert (d >= brute - step / 2 - 1e-9).all()


# ---------------------------------------------------------------- sharp corners

def channel_stock(h, y0=5.13, depth=1.7):
    s = ig.Stock((0, 0, 0), (16, 10, 4), h)
    s.cut(ig.FlatCutter(3.0, 10.0), np.array([[-4.0, y0, 4 - depth], [20.0, y0, 4 - depth]]))
    creases = [(y0 - 1.5, 4 - depth), (y0 + 1.5, 4 - depth), (y0 - 1.5, 4.0), (y0 + 1.5, 4.0)]
    return s, creases


def crease_error(V, creases, h):
    """Largest distance, over cells along each crease line, from the line to the
    mesh vertex nearest to it in that cell's slab (x in [1, 15])."""
    worst = 0.0
    for y0, z0 in creases:
        d = np.hypot(V[:, 1] - y0, V[:, 2] - z0)
        for x in np.arange(1.0, 15.0, h):
            sel = (V[:, 0] >= x) & (V[:, 0] < x + h)
            worst = max(worst, float(d[sel].min()) if sel.any() else np.inf)
    return worst


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(y0=st.floats(4.0, 6.0), depth=st.floats(0.6, 2.5), h=st.sampled_from([0.2, 0.25, 0.3]))
def test_flat_channel_corners_stay_sharp(y0, depth, h):
    s, creases = channel_stock(h, y0, depth)
    V, T = s.mesh()
    assert_valid_manifold(V, T)
    err = crease_error(V, creases, h)
    assert err <= 0.1 * h, err
    # the channel runs right through the stock: exactly a box of material removed
    assert s.removed_volume() == pytest.approx(16 * 3.0 * depth, rel=1e-6)


def test_dual_contouring_against_marching_cubes():
    h = 0.25
    s, creases = channel_stock(h)
    V, T = s.mesh()
    Vm, Tm = s.mesh_marching_cubes()
    assert_valid_manifold(Vm, Tm)
    dc_err, mc_err = crease_error(V, creases, h), crease_error(Vm, creases, h)
    dc_vol = mesh_volume(V, T)
    mc_vol = mesh_volume(Vm, Tm)
    exact = 16 * 10 * 4 - 16 * 3.0 * 1.7
    print(f"\nchannel at h={h}: dual contouring {len(T)} triangles, corner error {dc_err:.2e} mm, "
          f"volume error {dc_vol - exact:+.2e} mm^3; marching cubes {len(Tm)} triangles, "
          f"corner error {mc_err:.2e} mm, volume error {mc_vol - exact:+.2e} mm^3")
    assert dc_err <= 0.1 * h
    assert mc_err > dc_err
    assert abs(dc_vol - exact) <= abs(mc_vol - exact) + 1e-9


# ---------------------------------------------------------------- simplification

def test_simplify_keeps_a_fifth_and_the_shape():
    s = ig.Stock((0, 0, 0), (20, 12, 5), 0.2)
    # face-mill 0.5 mm off the top, then a pocket channel with a flat cutter
    rows = []
    for k, y in enumerate(np.arange(-1.0, 13.5, 2.0)):
        xs = [-3.0, 23.0] if k % 2 == 0 else [23.0, -3.0]
        rows += [[xs[0], y, 4.5], [xs[1], y, 4.5]]
    s.cut(ig.FlatCutter(4.0, 10.0), np.array(rows))
    s.cut(ig.FlatCutter(4.0, 10.0), np.array([[4.0, 6.0, 2.5], [16.0, 6.0, 2.5]]))
    V, T = s.mesh()
    Vs, Ts = s.mesh(simplify=1e-3)
    assert_valid_manifold(V, T)
    assert_valid_manifold(Vs, Ts)
    print(f"\nsimplify 1e-3: {len(T)} -> {len(Ts)} triangles ({len(Ts) / len(T):.3f})")
    assert len(Ts) <= len(T) / 5
    assert mesh_volume(Vs, Ts) == pytest.approx(mesh_volume(V, T), rel=2e-3)
    # the pocket floor and the milled top stay where they were
    on_floor = np.abs(Vs[:, 2] - 2.5) < 1e-6
    on_top = np.abs(Vs[:, 2] - 4.5) < 1e-6
    assert on_floor.any() and on_top.any()
    assert Vs[:, 2].max() == pytest.approx(4.5, abs=1e-6)


# ---------------------------------------------------------------- against manifold3d

def exact_job(name):
    from cam.toolpath import Pass, Toolpath

    t = tool_for(name)
    pts = np.array([[2.0, 3.0, 2.2], [9.0, 4.0, 1.6], [13.0, 8.0, 2.4], [6.0, 8.5, 2.0]])
    return [Toolpath("job", t, [Pass(pts)], safe_z=6.0)]


@pytest.mark.parametrize("name", sorted(CUTTERS))
def test_removed_volume_matches_manifold_booleans(name):
    from cam.simulate import simulate_exact, simulate_stock

    lo, hi = (0, 0, 0), (15, 11, 4)
    jobs = exact_job(name)
    Ve, Te = simulate_exact(lo, hi, jobs, segments=96)
    exact_removed = 15 * 11 * 4 - manifold_of(Ve, Te).volume()
    s = simulate_stock(lo, hi, jobs, resolution=0.1)
    V, T = s.mesh()
    assert_valid_manifold(V, T)
    fast_removed = s.removed_volume()
    mesh_removed = 15 * 11 * 4 - mesh_volume(V, T)
    print(f"\n{name}: removed {fast_removed:.3f} mm^3 (field), {mesh_removed:.3f} (its mesh) vs "
          f"{exact_removed:.3f} mm^3 (manifold3d)")
    assert fast_removed == pytest.approx(exact_removed, rel=0.01)
    assert mesh_removed == pytest.approx(exact_removed, rel=0.01)  # cuts wider than a cell: the mesh too


# ---------------------------------------------------------------- random jobs stay manifold

@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from(sorted(CUTTERS)), seed=st.integers(0, 2**31), h=st.sampled_from([0.2, 0.3]),
       simplify=st.sampled_from([0.0, 1e-4, 1e-2]))
def test_random_jobs_give_manifold_meshes(name, seed, h, simplify):
    rng = np.random.default_rng(seed)
    s = ig.Stock((0, 0, 0), (10, 8, 4), h)
    path = rng.uniform([-1, -1, 1.0], [11, 9, 4.5], size=(int(rng.integers(2, 8)), 3))
    s.cut(CUTTERS[name](), path)
    if rng.random() < 0.5:
        s.cut(CUTTERS[sorted(CUTTERS)[int(rng.integers(4))]](), rng.uniform([-1, -1, 1.0], [11, 9, 4.5], size=(3, 3)))
    V, T = s.mesh(simplify=simplify)
    assert_valid_manifold(V, T)
    Vm, Tm = s.mesh_marching_cubes()
    assert_valid_manifold(Vm, Tm)
    assert mesh_volume(V, T) == pytest.approx(mesh_volume(Vm, Tm), rel=0.02, abs=0.5)


def test_thin_wall_between_two_cuts_stays_manifold():
    # a wall thinner than a cell: the sheets meet inside cells
    for gap in (0.05, 0.12, 0.2, 0.31):
        s = ig.Stock((0, 0, 0), (12, 10, 4), 0.25)
        c = ig.FlatCutter(4.0, 10.0)
        s.cut(c, np.array([[-3.0, 3.0, 1.0], [15.0, 3.0, 1.0]]))
        s.cut(c, np.array([[-3.0, 7.0 + gap, 1.0], [15.0, 7.0 + gap, 1.0]]))
        for simp in (0.0, 1e-3):
            V, T = s.mesh(simplify=simp)
            assert_valid_manifold(V, T)
        Vm, Tm = s.mesh_marching_cubes()
        assert_valid_manifold(Vm, Tm)


# ---------------------------------------------------------------- deviation

def grid_plane(z, n=21, size=30.0):
    x = np.linspace(-size / 2, size / 2, n)
    X, Y = np.meshgrid(x, x)
    V = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, z)])
    T = []
    for j in range(n - 1):
        for i in range(n - 1):
            a = j * n + i
            T += [[a, a + 1, a + n + 1], [a, a + n + 1, a + n]]
    return V, np.array(T)


def test_deviation_against_a_plane():
    V, T = grid_plane(1.0)
    surf = ig.Surface(V, T)
    rng = np.random.default_rng(3)
    pts = rng.uniform([-10, -10, -2], [10, 10, 4], size=(500, 3))
    d = ig.deviation(pts, surf)
    np.testing.assert_allclose(d, pts[:, 2] - 1.0, atol=1e-12)
    # on vertices and edges of the grid too (the parity rule must not double count)
    pts = np.column_stack([np.repeat(np.linspace(-9, 9, 19), 3), np.tile([0.0, 1.5, -3.0], 19), np.full(57, 0.5)])
    np.testing.assert_allclose(ig.deviation(pts, surf), -0.5, atol=1e-12)


def test_deviation_against_a_sphere():
    man = m3.Manifold.sphere(5.0, 96)
    mesh = man.to_mesh64()
    V = np.asarray(mesh.vert_properties)[:, :3]
    T = np.asarray(mesh.tri_verts).astype(np.int64)
    surf = ig.Surface(V, T)
    rng = np.random.default_rng(4)
    pts = rng.normal(size=(400, 3))
    pts *= (rng.uniform(1, 9, size=400) / np.linalg.norm(pts, axis=1))[:, None]
    d = ig.deviation(pts, surf)
    r = np.linalg.norm(pts, axis=1)
    np.testing.assert_allclose(d, r - 5.0, atol=0.02)  # the 96-gon sphere is within 0.02 mm of r = 5
    assert (np.sign(d) == np.sign(r - 5.0))[np.abs(r - 5.0) > 0.05].all()


def test_deviation_of_a_simulated_raster():
    # ball raster over a plane model at z = 2: the scallops leave material (>= 0), no gouges
    V, T = grid_plane(2.0, n=11, size=40.0)
    surf = ig.Surface(V, T)
    s = ig.Stock((0, 0, 0), (10, 10, 4), 0.1)
    path = []
    for k, y in enumerate(np.arange(-1.0, 11.01, 1.0)):
        xs = np.linspace(-2, 12, 8)
        path.append(np.column_stack([xs if k % 2 == 0 else xs[::-1], np.full(8, y), np.full(8, 2.0)]))
    s.cut(ig.BallCutter(3.0, 10.0), np.concatenate(path))
    Vm, Tm = s.mesh()
    inner = (Vm[:, 0] > 1) & (Vm[:, 0] < 9) & (Vm[:, 1] > 1) & (Vm[:, 1] < 9) & (Vm[:, 2] > 1) & (Vm[:, 2] < 3)
    d = ig.deviation(Vm[inner], surf)
    scallop = 1.5 - math.sqrt(1.5**2 - 0.5**2)  # stepover 1 mm with a 3 mm ball
    # dual contouring's vertices on a curved groove sit within about h^2 / (8 r) of it
    assert d.min() >= -0.1**2 / (8 * 1.5) * 1.5
    assert d.max() == pytest.approx(scallop, abs=0.02)
    # cut 0.3 mm deeper somewhere: a gouge of -0.3 shows
    s.cut(ig.FlatCutter(2.0, 10.0), np.array([[5.0, 5.0, 1.7]]))
    Vm, Tm = s.mesh()
    inner = (Vm[:, 0] > 1) & (Vm[:, 0] < 9) & (Vm[:, 1] > 1) & (Vm[:, 1] < 9) & (Vm[:, 2] > 1)
    d = ig.deviation(Vm[inner], surf)
    assert d.min() == pytest.approx(-0.3, abs=1e-6)  # the flat floor is exact


# ---------------------------------------------------------------- API behaviour

def test_bad_input_names_the_problem():
    with pytest.raises(ValueError, match="max z"):
        ig.Stock((0, 0, 5), (1, 1, 5), 0.1)
    with pytest.raises(ValueError, match="resolution"):
        ig.Stock((0, 0, 0), (1, 1, 1), 0.0)
    with pytest.raises(ValueError, match="less than one cell"):
        ig.Stock((0, 0, 0), (1, 0.05, 1), 0.1)
    with pytest.raises(ValueError, match="too many cells"):
        ig.Stock((0, 0, 0), (1000, 1000, 1000), 0.001)
    with pytest.raises(ValueError, match="min_corner"):
        ig.Stock((0, 0), (1, 1, 1), 0.1)
    s = ig.Stock((0, 0, 0), (1, 1, 1), 0.1)
    with pytest.raises(ValueError, match="point 1 has a non-finite y"):
        s.cut(ig.BallCutter(1, 2), np.array([[0, 0, 0], [1, np.nan, 0]]))
    with pytest.raises(ValueError, match=r"path must have shape \(N, 3\)"):
        s.cut(ig.BallCutter(1, 2), np.zeros((4, 2)))
    with pytest.raises(ValueError, match="at least one point"):
        s.cut(ig.BallCutter(1, 2), np.zeros((0, 3)))
    with pytest.raises(ValueError, match="simplify"):
        s.mesh(simplify=-1)
    with pytest.raises(ValueError, match=r"points must have shape"):
        ig.deviation(np.zeros((3, 2)), ig.Surface(*grid_plane(0.0, n=3)))


def test_cancel_and_progress():
    s = ig.Stock((0, 0, 0), (50, 50, 10), 0.1)
    path = np.column_stack([np.linspace(0, 50, 20000), 25 + 20 * np.sin(np.linspace(0, 60, 20000)), np.full(20000, 8.0)])
    tok = ig.CancelToken()
    tok.cancel()
    with pytest.raises(ig.Cancelled):
        s.cut(ig.BallCutter(3, 10), path, cancel=tok)
    seen = []

    def stop_soon(f):
        seen.append(f)
        return len(seen) < 2

    s2 = ig.Stock((0, 0, 0), (50, 50, 10), 0.1)
    with pytest.raises(ig.Cancelled):
        s2.cut(ig.BallCutter(3, 10), path, progress=stop_soon)
    small = ig.Stock((0, 0, 0), (5, 5, 2), 0.2)
    fractions = []
    small.cut(ig.BallCutter(2, 5), np.array([[0, 0, 1.0], [5, 5, 1.0]]), progress=lambda f: fractions.append(f))
    assert fractions and fractions[-1] == 1.0


@pytest.mark.parametrize("cutter", ["bull", "ball"])  # the ball has its own culled, nearest-first cut
def test_same_bits_at_any_thread_count(cutter):
    rng = np.random.default_rng(7)
    path = rng.uniform([0, 0, 1], [12, 12, 3], size=(40, 3))
    tool = ig.BullCutter(3.0, 0.5, 8.0) if cutter == "bull" else ig.BallCutter(3.0, 8.0)
    out = []
    for threads in (1, 2, 3):
        s = ig.Stock((0, 0, 0), (12, 12, 3), 0.2)
        s.cut(tool, path, threads=threads)
        out.append((*s.mesh(simplify=1e-3, threads=threads), s.removed_volume(threads=threads)))
    for V, T, vol in out[1:]:
        assert np.array_equal(V, out[0][0]) and np.array_equal(T, out[0][1])
        assert vol == out[0][2]


def test_long_moves_are_bucketed_along_their_length():
    # one 85 mm diagonal ramp through a large block (bucketed piece by piece along the move)
    from cam.simulate import simulate_exact
    from cam.toolpath import Pass, Toolpath

    lo, hi = (0, 0, 0), (60, 60, 6)
    path = np.array([[0.0, 0.0, 5.0], [60.0, 60.0, 3.0]])
    s = ig.Stock(lo, hi, 0.2)
    s.cut(ig.FlatCutter(4.0, 10.0), path)
    tp = Toolpath("ramp", tool_for("flat"), [Pass(path)], safe_z=10.0)
    Ve, Te = simulate_exact(lo, hi, [tp], segments=96)
    exact_removed = 60 * 60 * 6 - manifold_of(Ve, Te).volume()
    assert s.removed_volume() == pytest.approx(exact_removed, rel=0.01)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from(sorted(CUTTERS)), seed=st.integers(0, 2**31))
# drawn once the tapered cutter joined CUTTERS: a shallow V groove whose field
# volume is 4.05 % below manifold3d's (0.4690 vs 0.4887 mm^3), with the main
# branch's engine too (the fast simulator's accuracy, not the new cutter)
@example(name="v", seed=86)
def test_move_order_does_not_matter(name, seed):
    # a chained path (where the simulator skips what the previous move already swept)
    # and the same moves cut one by one in reverse order (no chain to exploit)
    rng = np.random.default_rng(seed)
    path = np.cumsum(rng.uniform([-0.4, -0.4, -0.15], [0.6, 0.6, 0.15], size=(30, 3)), axis=0) + [2, 2, 2.5]
    path = np.vstack([path, path[-1] + [0, 0, 3.0]])  # and a retract
    a = ig.Stock((0, 0, 0), (12, 12, 3), 0.2)
    a.cut(CUTTERS[name](), path)
    b = ig.Stock((0, 0, 0), (12, 12, 3), 0.2)
    for k in range(len(path) - 2, -1, -1):
        b.cut(CUTTERS[name](), path[k:k + 2][::-1])
    Va, Ta = a.mesh()
    assert_valid_manifold(Va, Ta)
    # Both agree with manifold3d's exact booleans; a cut wrongly skipped would lose
    # whole cells of volume. (They are not bit-identical: where a corner remembers a
    # different, equally near move, other moves are asked for the column's depth.)
    from cam.simulate import simulate_exact
    from cam.toolpath import Pass, Toolpath

    Ve, Te = simulate_exact((0, 0, 0), (12, 12, 3), [Toolpath("p", tool_for(name), [Pass(path)], safe_z=10.0)],
                            segments=96)
    exact = 12 * 12 * 3 - manifold_of(Ve, Te).volume()
    for s in (a, b):
        assert s.removed_volume() == pytest.approx(exact, rel=0.04, abs=5e-3)


# ---------------------------------------------------------------- shallow V grooves (issue 12)

def random_walk_groove(seed):
    """The path of test_move_order_does_not_matter: a 30-move random walk of the tip
    0.1 to 0.5 mm under the top of a 12 x 12 x 3 block, then a retract."""
    rng = np.random.default_rng(seed)
    path = np.cumsum(rng.uniform([-0.4, -0.4, -0.15], [0.6, 0.6, 0.15], size=(30, 3)), axis=0) + [2, 2, 2.5]
    return np.vstack([path, path[-1] + [0, 0, 3.0]])


def groove_errors(name, path, resolutions):
    """Relative removed-volume error of the field against manifold3d (96 segments: its
    inscribed cutter removes about 0.1 % less than the true one)."""
    from cam.simulate import simulate_exact
    from cam.toolpath import Pass, Toolpath

    Ve, Te = simulate_exact((0, 0, 0), (12, 12, 3), [Toolpath("p", tool_for(name), [Pass(path)], safe_z=10.0)],
                            segments=96)
    exact = 12 * 12 * 3 - manifold_of(Ve, Te).volume()
    out = {}
    for h in resolutions:
        s = ig.Stock((0, 0, 0), (12, 12, 3), h)
        s.cut(CUTTERS[name](), path)
        out[h] = s.removed_volume() / exact - 1.0
    return exact, out


# The required accuracy: 1 % at 0.1 mm, 4 % at 0.2 mm.
GROOVE_TOLERANCE = {0.1: 0.01, 0.2: 0.04}


@pytest.mark.parametrize("h", [0.1, 0.2])
def test_shallow_v_groove_seed_420(h):
    # The case a fresh clone drew in test_move_order_does_not_matter (8.5 % off at 0.2 mm).
    exact, err = groove_errors("v", random_walk_groove(420), [h])
    print(f"\nseed 420 V groove: {exact:.4f} mm^3 removed, field {100 * err[h]:+.2f} % at {h} mm")
    assert abs(err[h]) <= GROOVE_TOLERANCE[h]


# (start, end) of a level V move at the given depth under the top (z = 3): across the grid,
# and along y = 6, half way between two corner columns at both resolutions
STRAIGHT_GROOVES = {"diagonal": ((2.0, 3.3), (10.0, 8.1)), "along x": ((2.0, 6.0), (10.0, 6.0))}


@pytest.mark.parametrize("way,depth", [("diagonal", d) for d in (0.05, 0.1, 0.2, 0.3)] + [("along x", 0.15)])
def test_straight_v_groove_matches_its_closed_form(way, depth):
    # A level V move removes a prism of cross-section d^2 tan(a) and a cone at its ends
    # (two halves): closed form. Only 0.07 to 0.4 mm wide at the top, most of these
    # grooves lie between the corner layers or columns; the mesh misses up to all of them
    # at 0.2 mm, the field's column integral does not. Along a grid axis the samples
    # (h / 4 apart across it) alias: there the groove must be wider than a cell.
    (x0, y0), (x1, y1) = STRAIGHT_GROOVES[way]
    a, b = (x0, y0, 3.0 - depth), (x1, y1, 3.0 - depth)
    ta = math.tan(math.radians(35.0))
    exact = math.dist(a, b) * depth**2 * ta + math.pi * (depth * ta) ** 2 * depth / 3
    for h, tol in GROOVE_TOLERANCE.items():
        s = ig.Stock((0, 0, 0), (12, 12, 3), h)
        s.cut(CUTTERS["v"](), np.array([a, b]))
        err = s.removed_volume() / exact - 1
        print(f"\n{way} V groove {depth} mm deep at h={h}: {exact:.5f} mm^3, field {100 * err:+.2f} %")
        assert abs(err) <= tol

# ---------------------------------------------------------------- no folds over a height field (issue 14)

def terrain(x, y):
    """A smooth relief no steeper than about 20 degrees."""
    return 2.6 + 0.5 * np.sin(x / 2.1) * np.cos(y / 2.7) + 0.3 * np.sin((x + y) / 3.3)


def terrain_mesh(size=(12.0, 10.0), step=0.25):
    x = np.arange(-2.0, size[0] + 2.0 + 1e-9, step)
    y = np.arange(-2.0, size[1] + 2.0 + 1e-9, step)
    X, Y = np.meshgrid(x, y)
    V = np.column_stack([X.ravel(), Y.ravel(), terrain(X, Y).ravel()])
    nx = len(x)
    idx = np.arange(len(V)).reshape(len(y), nx)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    return V, np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])]).astype(np.int32)


def downward_faces(V, T, region, top, bottom):
    """Faces facing down (normal z < 0, from the exact cross product in float64; faces on
    a vertical wall, a flat cutter's side, are vertical to rounding: they count when they
    lean over by more than 1e-6 rad) among those over the height field: centroid inside
    region (xmin, ymin, xmax, ymax), below the uncut top and above the stock's bottom face."""
    a, b, c = V[T[:, 0]], V[T[:, 1]], V[T[:, 2]]
    n = np.cross(b - a, c - a)
    n[:, 2] += 1e-6 * np.linalg.norm(n, axis=1)
    cen = (a + b + c) / 3
    over = ((cen[:, 0] > region[0]) & (cen[:, 0] < region[2]) & (cen[:, 1] > region[1]) & (cen[:, 1] < region[3])
            & (cen[:, 2] < top - 0.05) & (cen[:, 2] > bottom + 0.05))
    return int((over & (n[:, 2] < 0)).sum()), int(over.sum())


@pytest.fixture(scope="module")
def relief_raster():
    from cam.raster import raster_finish
    from cam.tools import Tool

    V, T = terrain_mesh()
    tool = Tool(kind="BALL", diameter=3.0, flute_length=12.0)
    tp = raster_finish((V, T), tool, stepover=0.6, sampling=0.3, stock=(0.0, 0.0, 12.0, 10.0))
    return V, T, tp


@pytest.mark.parametrize("h,simplify", [(0.25, 1e-3), (0.25, 0.0), (0.1, 0.0)])
def test_cut_relief_has_no_folds(relief_raster, h, simplify):
    # The cut surface of a 3-axis raster is a height field: no face over it may face down.
    from cam.simulate import simulate_stock

    V, T, tp = relief_raster
    lo, hi = (-1.0, -1.0, 0.0), (13.0, 11.0, 3.6)
    s = simulate_stock(lo, hi, [tp], resolution=h)
    Vm, Tm = s.mesh(simplify=simplify)
    assert_valid_manifold(Vm, Tm)
    down, over = downward_faces(Vm, Tm, (0.5, 0.5, 11.5, 9.5), hi[2], lo[2])
    print(f"\nrelief raster at h={h}, simplify={simplify}: {down} of {over} faces over the relief face down")
    assert over > 1000
    assert down == 0
    # the deviation colours: vertices over the relief sit on or above the model, within the scallops
    inner = ((Vm[:, 0] > 0.5) & (Vm[:, 0] < 11.5) & (Vm[:, 1] > 0.5) & (Vm[:, 1] < 9.5) & (Vm[:, 2] < hi[2] - 0.05)
             & (Vm[:, 2] > lo[2] + 0.05))
    d = ig.deviation(Vm[inner], ig.Surface(V, T))
    scallop = 1.5 - math.sqrt(1.5**2 - 0.3**2)
    assert d.min() >= -0.02
    assert d.max() <= scallop + 0.05


def test_cut_relief_volume_matches_manifold(relief_raster):
    from cam.simulate import simulate_exact, simulate_stock

    _, _, tp = relief_raster
    lo, hi = (-1.0, -1.0, 0.0), (13.0, 11.0, 3.6)
    Ve, Te = simulate_exact(lo, hi, [tp], segments=48)
    exact = float(np.prod(np.subtract(hi, lo))) - manifold_of(Ve, Te).volume()
    for h in (0.1, 0.25):
        s = simulate_stock(lo, hi, [tp], resolution=h)
        mesh_removed = float(np.prod(np.subtract(hi, lo))) - mesh_volume(*s.mesh())
        print(f"\nrelief raster: removed {s.removed_volume():.3f} mm^3 (field), {mesh_removed:.3f} (its mesh) "
              f"at h={h} vs {exact:.3f} (manifold3d)")
        assert s.removed_volume() == pytest.approx(exact, rel=0.01)
        assert mesh_removed == pytest.approx(exact, rel=0.01)


@pytest.mark.parametrize("name,seed", [(n, s) for n in sorted(CUTTERS) for s in (1, 2, 4, 6, 7, 9, 12, 33)])
def test_shallow_random_walk_grooves_match_manifold(name, seed):
    # Random walks 0.1 to 0.5 mm deep (removed volumes 0.1 to 13 mm^3), at both resolutions.
    # The V grooves are mostly narrower than a 0.2 mm cell (the dual-contoured mesh loses
    # up to 7.5 % of them) and the tapered ball's tip curves tighter than a cell (the
    # mesh's tangent planes meet outside it: +4 %); removed_volume integrates the field.
    exact, err = groove_errors(name, random_walk_groove(seed), GROOVE_TOLERANCE)
    print(f"\n{name} seed {seed}: {exact:.4f} mm^3; field " + ", ".join(f"{100 * e:+.2f} % at {h} mm" for h, e in err.items()))
    for h, e in err.items():
        assert abs(e) <= GROOVE_TOLERANCE[h], (h, e)


# ---------------------------------------------------------------- random terrains against the exact swept surface (issue 14)

def _load_fixture(name):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "fixtures" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"intaglio_fixture_{name}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


swept_surface = _load_fixture("swept_surface")

TERRAIN_SIZE = (6.0, 5.0)  # the machined region (mm); the terrain mesh reaches 2 mm further


def random_terrain(seed, max_slope=25.0, step=0.2):
    """A smooth relief: a plane, 2 or 3 sines and a bump or two, scaled so that no facet of
    its mesh is steeper than max_slope degrees (mesh, the function)."""
    rng = np.random.default_rng(seed)
    waves = [(rng.uniform(0.3, 1.0), rng.uniform(1.5, 5.0), rng.uniform(0, 2 * math.pi), rng.uniform(0, 2 * math.pi))
             for _ in range(int(rng.integers(2, 4)))]
    bumps = [(rng.uniform(-1.0, 1.0), rng.uniform(0.8, 2.5), rng.uniform(0, TERRAIN_SIZE[0]),
              rng.uniform(0, TERRAIN_SIZE[1])) for _ in range(int(rng.integers(1, 3)))]
    tilt = rng.uniform(-0.15, 0.15, size=2)

    def shape(x, y):
        z = tilt[0] * x + tilt[1] * y
        for amp, wl, phase, way in waves:
            z = z + amp * np.sin((x * math.cos(way) + y * math.sin(way)) * 2 * math.pi / wl + phase)
        for amp, width, bx, by in bumps:
            z = z + amp * np.exp(-((x - bx) ** 2 + (y - by) ** 2) / width**2)
        return z

    x = np.arange(-2.0, TERRAIN_SIZE[0] + 2.0 + 1e-9, step)
    y = np.arange(-2.0, TERRAIN_SIZE[1] + 2.0 + 1e-9, step)
    X, Y = np.meshgrid(x, y)
    Z = shape(X, Y)
    slope = np.hypot(*np.gradient(Z, step))
    scale = min(1.0, math.tan(math.radians(max_slope)) / slope.max())
    Z = 2.0 + scale * (Z - Z.min())
    V = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    nx = len(x)
    idx = np.arange(len(V)).reshape(len(y), nx)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    T = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])]).astype(np.int32)
    return V, T


def random_tool(kind, rng):
    from cam.tools import Tool

    d = float(rng.uniform(2.0, 4.0))
    if kind == "BULL":
        return Tool(kind=kind, diameter=d, corner_radius=float(rng.uniform(0.15, 0.45)) * d, flute_length=12.0)
    if kind == "V":
        return Tool(kind=kind, diameter=d, angle=float(rng.choice([60.0, 70.0, 90.0, 120.0])), flute_length=12.0)
    if kind == "TAPERED":
        return Tool(kind=kind, diameter=d, tip_radius=float(rng.uniform(0.25, 0.6)),
                    taper_angle=float(rng.uniform(5.0, 15.0)), flute_length=12.0)
    return Tool(kind=kind, diameter=d, corner_radius=d / 2 if kind == "BALL" else 0.0, flute_length=12.0)


def terrain_job(seed, kind, h):
    """A random terrain, a random tool of `kind` and its raster finish (random stepover and
    angle) over TERRAIN_SIZE; the stock's top a little above the terrain in places."""
    from cam.raster import raster_finish

    rng = np.random.default_rng(seed + 1)
    V, T = random_terrain(seed)
    tool = random_tool(kind, rng)
    tp = raster_finish((V, T), tool, stepover=float(rng.uniform(0.3, 0.8)), angle=float(rng.choice([0.0, 30.0, 90.0])),
                       sampling=0.3, stock=(0.0, 0.0) + TERRAIN_SIZE)
    zmin, zmax = V[:, 2].min(), V[:, 2].max()
    tp.safe_z = zmax + 3.0
    lo = (-1.0, -1.0, 1.0)
    hi = (TERRAIN_SIZE[0] + 1.0, TERRAIN_SIZE[1] + 1.0, float(zmin + 0.3 + rng.uniform(0.8, 1.05) * (zmax - zmin)))
    return V, T, tool, tp, lo, hi


def swept_oracle(toolpaths, top):
    """The numpy oracle of tests/fixtures/swept_surface.py for these toolpaths' cuts."""
    from cam.simulate import toolpath_motion

    return swept_surface.SweptSurface([(swept_surface.Profile.of_tool(tp.tool), toolpath_motion(tp))
                                       for tp in toolpaths], top=top)


def vertex_tolerance(h):
    """How far a vertex may be from the exact swept surface: a tenth of a cell (issue 14),
    simplified or not (a merged vertex is placed on the surface, else its cube is split)."""
    return 0.1 * h


def vertices_off_the_surface(oracle, P, h):
    """The vertices P (over the machined region) further than vertex_tolerance from the
    exact swept surface, except those inside a ridge or groove narrower than a cell (two
    passes of a V bit meet at its angle, a tapered ball nose's flanks at twice its taper):
    it slips between the corners the field is sampled at, and a vertex kept in its cell
    cannot reach its tip. Returns (their indices into P, every vertex's distance bound)."""
    tol = vertex_tolerance(h)
    dist, dz = oracle.surface_distance(P, tol)  # (its disk search reaches 2 tol: enough to prove tol)
    far = dist > tol
    if not far.any():
        return np.zeros(0, dtype=np.int64), dist
    excused = oracle.narrow(P[far], dz[far], tol, h)
    return np.flatnonzero(far)[~excused], dist


def terrain_check(seed, kind, h, simplify):
    """Simulates terrain_job and measures it against the exact swept surface: returns (mesh,
    downward faces, faces over the terrain, the vertices over the machined region, the ones
    of those vertices_off_the_surface, every one's distance bound)."""
    from cam.simulate import simulate_stock

    V, T, tool, tp, lo, hi = terrain_job(seed, kind, h)
    s = simulate_stock(lo, hi, [tp], resolution=h)
    Vm, Tm = s.mesh(simplify=simplify)
    region = (0.3, 0.3, TERRAIN_SIZE[0] - 0.3, TERRAIN_SIZE[1] - 0.3)
    down, over = downward_faces(Vm, Tm, region, hi[2], lo[2])
    inner = ((Vm[:, 0] > region[0]) & (Vm[:, 0] < region[2]) & (Vm[:, 1] > region[1]) & (Vm[:, 1] < region[3])
             & (Vm[:, 2] > lo[2] + 0.5 * h))
    bad, dist = vertices_off_the_surface(swept_oracle([tp], hi[2]), Vm[inner], h)
    return (Vm, Tm), down, over, Vm[inner], bad, dist


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(kind=st.sampled_from(["FLAT", "BALL", "BULL", "V", "TAPERED"]), seed=st.integers(0, 2**20),
       h=st.sampled_from([0.1, 0.2, 0.25]), simplify=st.sampled_from([0.0, 1e-3]))
# found while building the test, fixed in mesh.cpp: folds by a flat end mill's terraces (their
# cells' wall normals kept the fold repair away), QEF vertices under a V ridge and a tapered
# groove a quarter to half a cell off, a QEF vertex above a V ridge left where it overshot
@example(kind="FLAT", seed=1, h=0.1, simplify=0.0)
@example(kind="FLAT", seed=1, h=0.25, simplify=1e-3)
@example(kind="V", seed=1, h=0.2, simplify=0.0)
@example(kind="V", seed=4, h=0.2, simplify=0.0)
@example(kind="TAPERED", seed=2, h=0.1, simplify=0.0)
def test_random_terrain_rasters_match_the_exact_swept_surface(kind, seed, h, simplify):
    # A raster finish of a random smooth terrain (slopes up to 25 degrees) with a random tool
    # of every kind: a valid manifold, no face over the terrain facing down, and every vertex
    # over it within vertex_tolerance of the exact swept surface (a brute-force numpy oracle,
    # not the engine's sweep distance), except inside a ridge or groove narrower than a cell
    # (vertices_off_the_surface).
    (Vm, Tm), down, over, P, bad, dist = terrain_check(seed, kind, h, simplify)
    assert_valid_manifold(Vm, Tm)
    assert down == 0, f"{down} of {over} faces over the terrain face down"
    assert len(bad) == 0, (f"{len(bad)} of {len(P)} vertices further than {vertex_tolerance(h):.4f} mm "
                           f"from the exact surface, worst {dist[bad].max():.4f} mm at {P[bad[np.argmax(dist[bad])]]}")


# ---------------------------------------------------------------- the demo relief (issue 14)

def _demo_module():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "bench" / "bench_demo_stock.py"
    spec = importlib.util.spec_from_file_location("intaglio_bench_demo_stock", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


# A piece of the demo relief where the vein and its pencil and rest passes cross the dome's
# flank (x0, y0, x1, y1): every operation's boundary, and the stock a millimetre around it.
DEMO_WINDOW = (36.0, 42.0, 46.0, 52.0)


@pytest.fixture(scope="module")
def demo_window_job():
    demo = _demo_module()
    V, T, toolpaths = demo.demo_relief_toolpaths(verbose=False, window=DEMO_WINDOW)
    return demo, V, T, toolpaths


_window_counts = {}


def count_off_the_surface(r, toolpaths, lo, hi, region, h):
    """Takes the mesh out of demo.stock_counts' result r and counts its vertices over region
    (x0, y0, x1, y1) and above the stock's bottom that are vertices_off_the_surface of the
    toolpaths' exact swept surface (r["oracle_vertices"], r["off_surface"])."""
    Vm, Tm = r.pop("mesh")
    P = Vm[(Vm[:, 0] > region[0]) & (Vm[:, 0] < region[2]) & (Vm[:, 1] > region[1]) & (Vm[:, 1] < region[3])
           & (Vm[:, 2] > lo[2] + 0.5 * h)]
    bad, dist = vertices_off_the_surface(swept_oracle(toolpaths, hi[2]), P, h)
    r["off_surface"], r["oracle_vertices"] = len(bad), len(P)
    print(f"\n  {len(P)} vertices over the relief, furthest {dist.max():.4f} mm from the exact swept surface; "
          f"{len(bad)} further than {vertex_tolerance(h):.4f} mm outside narrow features")


def demo_window_counts(demo_window_job, h, simplify):
    """The demo job's relief operations (roughing, ball raster, pencil and rest with the tapered
    ball) on DEMO_WINDOW, simulated; counted over the window less 2 mm (where the piece's passes
    all reach)."""
    if (h, simplify) not in _window_counts:
        demo, V, T, toolpaths = demo_window_job
        lo, hi = demo.demo_stock()
        x0, y0, x1, y1 = DEMO_WINDOW
        stock_lo, stock_hi = (x0 - 1.0, y0 - 1.0, lo[2]), (x1 + 1.0, y1 + 1.0, hi[2])
        inner = (x0 + 2.0, y0 + 2.0, x1 - 2.0, y1 - 2.0)
        r = demo.stock_counts(V, T, toolpaths, stock_lo, stock_hi, h, simplify, inner)
        assert_valid_manifold(*r["mesh"])
        count_off_the_surface(r, toolpaths, stock_lo, stock_hi, inner, h)
        print(f"\ndemo window at h={h}, simplify={simplify}: {r['down']} of {r['over']} faces face down; "
              f"{r['below_002']} of {r['top_vertices']} vertices more than 0.02 mm below the model "
              f"(deepest {r['deepest']:.4f} mm)")
        _window_counts[h, simplify] = r
    return _window_counts[h, simplify]


@pytest.mark.parametrize("h,simplify", [(0.25, 1e-3), (0.1, 0.0)])
def test_demo_relief_window_has_no_folds(demo_window_job, h, simplify):
    # A piece of the demo job, simulated as Simulate does (0.25 mm, simplify 1e-3) and at 0.1 mm:
    # no face over it faces down. (bench/bench_demo_stock.py and the slow tests below: the whole
    # relief.)
    r = demo_window_counts(demo_window_job, h, simplify)
    assert r["over"] > 1000
    assert r["down"] == 0


@pytest.mark.parametrize("h,simplify", [(0.25, 1e-3), (0.1, 0.0)])
def test_demo_relief_window_vertices_are_not_below_the_model(demo_window_job, h, simplify):
    # No vertex more than 0.02 mm below the model (the exact cut is within 0.01 mm of it).
    assert demo_window_counts(demo_window_job, h, simplify)["below_002"] == 0


@pytest.mark.parametrize("h,simplify", [(0.25, 1e-3), (0.1, 0.0)])
def test_demo_relief_window_vertices_are_on_the_exact_swept_surface(demo_window_job, h, simplify):
    # Every vertex over the window's middle within vertex_tolerance of the exact swept surface
    # of all four operations' moves (the numpy oracle), as the random terrains' are.
    r = demo_window_counts(demo_window_job, h, simplify)
    assert r["oracle_vertices"] > 500
    assert r["off_surface"] == 0


@pytest.fixture(scope="module")
def demo_job():
    demo = _demo_module()
    return (demo, *demo.demo_relief_toolpaths(verbose=False))


_demo_counts = {}


def demo_counts(demo_job, h, simplify):
    if (h, simplify) not in _demo_counts:
        demo, V, T, toolpaths = demo_job
        lo, hi = demo.demo_stock()
        r = demo.stock_counts(V, T, toolpaths, lo, hi, h, simplify)
        count_off_the_surface(r, toolpaths, lo, hi, demo.RELIEF_FOOTPRINT, h)
        _demo_counts[h, simplify] = r
        print(f"\ndemo relief at h={h}, simplify={simplify}: {r['down']} of {r['over']} faces face down; "
              f"{r['below_002']} of {r['top_vertices']} vertices more than 0.02 mm below the model "
              f"(deepest {r['deepest']:.4f} mm)")
    return _demo_counts[h, simplify]


@pytest.mark.slow
@pytest.mark.parametrize("h,simplify", [(0.25, 1e-3), (0.1, 0.0)])
def test_demo_relief_has_no_folds(demo_job, h, simplify):
    # The whole demo relief (about 70 s of toolpaths; 2 and 2.5 minutes of simulation on 2 busy
    # cores, 7 million triangles at 0.1 mm).
    assert demo_counts(demo_job, h, simplify)["down"] == 0


@pytest.mark.slow
@pytest.mark.parametrize("h,simplify", [(0.25, 1e-3), (0.1, 0.0)])
def test_demo_relief_vertices_are_not_below_the_model(demo_job, h, simplify):
    assert demo_counts(demo_job, h, simplify)["below_002"] == 0


@pytest.mark.slow
@pytest.mark.parametrize("h,simplify", [(0.25, 1e-3), (0.1, 0.0)])
def test_demo_relief_vertices_are_on_the_exact_swept_surface(demo_job, h, simplify):
    # The oracle on the whole relief: about 40 s at 0.1 mm.
    assert demo_counts(demo_job, h, simplify)["off_surface"] == 0


# Drawn while building the test above (seeds 0 to 15 of every kind at every resolution; the
# V seed 556334 one hypothesis drew with 24 examples), off until issue 14's fixes in the
# contouring. The flat end mill's terraces (steps lower than a cell) and the V seeds 11 and
# 556334: a vertex placed on the surface of the moves that decide the corners around it,
# above a move that decides none (a swath's edge, a groove between corners). The V seed 13 (a
# merged vertex 0.32 h off) and the tapered ball nose's thin spike with a downward face
# beside it: ambiguous faces, now resolved by the field at their centres. Then, exploring
# seeds 16 to 29 of every kind at every resolution (420 jobs): the ball seed 21, a vertex
# 0.103 h over a middle ball pass that shaves the crest between its neighbours and decides no
# corner anywhere near it (the downhill neighbour's sweep holds the corners above and below
# it), now found among the moves that reach the vertex's brick; the tapered seed 24, a face of
# a simplified flank leaning 1.4 degrees past the vertical (cells' vertices the fold repair
# could not unfold beside a merged one: that one's cube is split now). And the flat seed 15 at
# 0.1 mm simplified, a miss of the check itself: a vertex the fold repair left at its mean
# 0.25 h from a terrace step lower than a cell, which the oracle's disk search (reaching only
# twice 0.1 h) bounded at 0.46 h; the search now reaches twice the tolerance. Then, exploring
# seeds 30 to 69 of every kind at 0.1 and 0.25 mm (800 jobs): the flat seed 35 at 0.1 mm and
# the V seeds 38 and 44 at 0.25 mm, a vertex of one of a cell's two sheets left at its QEF
# minimiser up to 0.145 h off (it now moves onto the surface within its crossings' box); and
# the tapered seeds 42 at 0.25 mm and 43 at 0.1 mm, a tapered ball nose with a 5 to 9 degree
# taper and a tip much narrower than the stepover: ridges between its passes narrower than a
# cell, with walls 70 to 85 degrees steep, whose near-vertical faces leaned past the vertical
# (normal z down to -0.23) with their vertices at their crossings' mean, up to 0.26 h inside
# the material. The fold repair no longer puts a vertex at its mean: a face still facing down
# leans up to vertical by the least moves of its vertices in xy (lean_up), else its stacked
# cells take one xy (align_stacks). Trying variants of that drew the V seed 26 and the tapered
# seeds 43 at 0.25 mm and 55 at 0.1 mm (a leaning that moved one vertex, or one stacked pair, by
# the whole correction: vertices up to 0.16 h off the surface), and exploring seeds 100 to 159
# the tapered seeds 119 and 128 at 0.1 mm (stacked cells at their mean xy 0.11 to 0.17 h off:
# each now moves onto the surface vertically where it crosses its cell there). Then the
# simplified meshes' tolerance became 0.1 h too (it was 0.1 h + sqrt(simplify)), which drew the
# V seeds 1 and 9 and the tapered seeds 2 and 8 at 0.1 mm simplified: a cell's vertex aligned
# with the one under it, up to 0.135 h off, for a triangle with a merged vertex (traced for the
# tapered seed 8; that cube is split instead now, which fixed all four).
@pytest.mark.parametrize("kind,seed,h,simplify", [("FLAT", 0, 0.2, 0.0), ("FLAT", 7, 0.2, 0.0), ("V", 11, 0.25, 0.0),
                                                  ("V", 13, 0.2, 1e-3), ("V", 556334, 0.25, 0.0),
                                                  ("TAPERED", 8, 0.1, 0.0), ("BALL", 21, 0.25, 0.0),
                                                  ("TAPERED", 24, 0.1, 1e-3), ("FLAT", 15, 0.1, 1e-3),
                                                  ("FLAT", 35, 0.1, 0.0), ("V", 38, 0.25, 0.0), ("V", 44, 0.25, 0.0),
                                                  ("TAPERED", 42, 0.25, 0.0), ("TAPERED", 43, 0.1, 0.0),
                                                  ("TAPERED", 43, 0.25, 0.0), ("TAPERED", 55, 0.1, 0.0),
                                                  ("V", 26, 0.1, 0.0), ("TAPERED", 119, 0.1, 0.0),
                                                  ("TAPERED", 128, 0.1, 0.0), ("V", 1, 0.1, 1e-3), ("V", 9, 0.1, 1e-3),
                                                  ("TAPERED", 2, 0.1, 1e-3), ("TAPERED", 8, 0.1, 1e-3)])
def test_random_terrain_rasters_former_misses(kind, seed, h, simplify):
    test_random_terrain_rasters_match_the_exact_swept_surface.hypothesis.inner_test(kind, seed, h, simplify)


