"""Arc fitter (intaglio_native.fit_polyline through cam.arcfit): property tests
(hypothesis) that every fitted path keeps the contract element by element
(tests/fixtures/arcfit_contract.py, an independent brute-force checker) and
that the fitted lines and arcs, sampled, stay within tolerance of the original
polyline both ways."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

from cam.arcfit import DEFAULT_MAX_SWEEP, FittedPath, dedupe, fit_polyline

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fixtures"))
from arcfit_contract import check_contract, expected_points  # noqa: E402

MIN_RADIUS = 0.05


def sample_step(tol):
    return max(tol / 3.0, 0.001)


def sampling_slack(tol, min_radius=MIN_RADIUS):
    # chords between arc samples sag inside the arc by at most step^2 / (8 r)
    return sample_step(tol) ** 2 / (8 * min_radius) + 1e-9


def to_polyline_distance(q, poly, cap):
    """3D distance from each point of q to the polyline poly where it is
    below cap (inf otherwise); candidate segments from a 2D STRtree."""
    if len(poly) == 1:
        d = np.linalg.norm(q - poly[0], axis=1)
        return np.where(d <= cap, d, np.inf)
    a, b = poly[:-1], poly[1:]
    tree = shapely.STRtree(shapely.linestrings(np.stack([a[:, :2], b[:, :2]], axis=1)))
    qi, si = tree.query(shapely.points(q[:, :2]), predicate="dwithin", distance=cap)
    best = np.full(len(q), np.inf)
    if len(qi):
        aa, bb, qq = a[si], b[si], q[qi]
        d = bb - aa
        dd = np.einsum("ij,ij->i", d, d)
        t = np.clip(np.einsum("ij,ij->i", qq - aa, d) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
        dist = np.linalg.norm(qq - (aa + t[:, None] * d), axis=1)
        np.minimum.at(best, qi, dist)
    return best


def densify(p, step):
    """Points along the polyline p at most step apart (vertices kept)."""
    if len(p) < 2:
        return p.copy()
    seg = p[1:] - p[:-1]
    n = np.maximum(1, np.ceil(np.linalg.norm(seg, axis=1) / step).astype(int))
    owner = np.repeat(np.arange(len(seg)), n)
    first = np.repeat(np.cumsum(n) - n, n)
    f = (np.arange(n.sum()) - first + 1) / n[owner]
    return np.concatenate([p[:1], p[owner] + f[:, None] * seg[owner]])


def FittedPath1(fit, k):
    """Element k of a fitted path as a fitted path of its own."""
    s, e = fit.starts()[k], fit.ends[k]
    return FittedPath(points=fit.points[s:e + 1], ends=np.array([e - s]), is_arc=fit.is_arc[k:k + 1],
                      centers=fit.centers[k:k + 1], ccw=fit.ccw[k:k + 1], sweeps=fit.sweeps[k:k + 1])


def check_fit(pts, tol, max_samples=None, **kw):
    """Fit, check the contract element by element, then sample the fitted
    path and check both-way distances to the polyline (skipped when that
    would take more than max_samples samples)."""
    fit = fit_polyline(pts, tol, **kw)
    check_contract(fit, pts, tol, **kw)
    P = fit.points
    np.testing.assert_array_equal(P, dedupe(pts))
    starts = fit.starts()
    step = sample_step(tol)
    arc_length = float(np.sum(fit.sweeps * np.hypot(*(P[starts, :2] - np.nan_to_num(fit.centers)).T)))
    length = float(np.linalg.norm(np.diff(P, axis=0), axis=1).sum()) + arc_length
    if max_samples is not None and length / step > max_samples:
        return fit
    limit = tol + sampling_slack(tol, kw.get("min_radius", MIN_RADIUS))
    # the whole paths both ways, then each arc against the polyline it
    # replaces (stronger than the whole-path distance, where another part of
    # the path could pass nearby)
    dense = fit.sample(step)
    d1 = to_polyline_distance(dense, P, 2 * limit)
    d2 = to_polyline_distance(densify(P, step), dense, 2 * limit)
    assert d1.max() <= limit, f"fitted path {d1.max():.6f} mm from the polyline (tol {tol})"
    assert d2.max() <= limit, f"polyline {d2.max():.6f} mm from the fitted path (tol {tol})"
    for k in np.flatnonzero(fit.is_arc):
        s, e = starts[k], fit.ends[k]
        piece = FittedPath1(fit, k).sample(step)
        local = P[s:e + 1]
        d1 = to_polyline_distance(piece, local, 2 * limit)
        d2 = to_polyline_distance(densify(local, step), piece, 2 * limit)
        assert d1.max() <= limit, f"arc {k}: fitted path {d1.max():.6f} mm from the polyline (tol {tol})"
        assert d2.max() <= limit, f"arc {k}: polyline {d2.max():.6f} mm from the fitted path (tol {tol})"
    assert np.allclose(dense[0], P[0]) and np.allclose(dense[-1], P[-1])
    # a peer's measure for planar cases: GEOS discrete Hausdorff distance of the whole paths
    if np.ptp(P[:, 2]) == 0 and 1 < len(P) and len(dense) < 3000:
        h = shapely.hausdorff_distance(shapely.linestrings(dense[:, :2]), shapely.linestrings(P[:, :2]),
                                       densify=0.25)
        assert h <= limit
    return fit


tolerances = st.sampled_from([0.001, 0.005, 0.01, 0.05])


@st.composite
def noisy_arcs(draw):
    tol = draw(tolerances)
    r = draw(st.floats(0.2, 300.0))
    sweep = min(draw(st.floats(0.05, 3.5 * math.pi)), 2000 * tol / r)
    n = draw(st.integers(3, 300))
    cx, cy = draw(st.floats(-500, 500)), draw(st.floats(-500, 500))
    a0 = draw(st.floats(-math.pi, math.pi))
    sign = draw(st.sampled_from([1.0, -1.0]))
    noise = draw(st.floats(0.0, 1.0)) * tol
    dz = draw(st.sampled_from([0.0, 0.0, draw(st.floats(-5.0, 5.0))]))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    ang = a0 + sign * np.linspace(0.0, sweep, n)
    rr = r + rng.uniform(-noise, noise, n)
    z = np.full(n, -1.0) + dz * np.linspace(0.0, 1.0, n) + rng.uniform(-noise, noise, n) * (dz != 0)
    pts = np.column_stack([cx + rr * np.cos(ang), cy + rr * np.sin(ang), z])
    return pts, tol


@st.composite
def random_walks(draw):
    tol = draw(tolerances)
    n = draw(st.integers(2, 120))
    seed = draw(st.integers(0, 2**32 - 1))
    scale = tol * draw(st.sampled_from([0.5, 5.0, 50.0, 500.0]))
    flat = draw(st.booleans())
    rng = np.random.default_rng(seed)
    steps = rng.normal(size=(n, 3)) * scale
    if flat:
        steps[:, 2] = 0.0
    # smooth some walks so that long lines and arcs can appear
    if draw(st.booleans()):
        steps = np.cumsum(steps, axis=0) * 0.1
    return np.cumsum(steps, axis=0), tol


@st.composite
def offset_loops(draw):
    """Rounded polygons like pocket offsets: straight sides and corner arcs,
    sampled finely or coarsely, closed."""
    tol = draw(tolerances)
    k = draw(st.integers(3, 7))
    size = draw(st.floats(2.0, 60.0)) * min(1.0, 2000 * tol / 60.0)
    rc = draw(st.floats(0.02, 0.3)) * size
    sag = draw(st.sampled_from([tol / 10, tol / 2, tol, 3 * tol]))
    step = draw(st.floats(0.01, 0.5)) * size
    z = draw(st.floats(-10, 0))
    pts = []
    for i in range(k):
        a = 2 * math.pi * i / k
        c = np.array([size * math.cos(a), size * math.sin(a)])
        a_start, a_end = a - math.pi / k, a + math.pi / k
        dth = 2 * math.acos(max(-1.0, 1 - sag / rc)) if sag < 2 * rc else math.pi
        m = max(2, int(math.ceil((a_end - a_start) / dth)) + 1)
        arc = [c + rc * np.array([math.cos(t), math.sin(t)]) for t in np.linspace(a_start, a_end, m)]
        if pts:
            e = pts[-1]
            s = arc[0]
            nseg = max(1, int(math.ceil(np.linalg.norm(s - e) / step)))
            pts += [e + f * (s - e) for f in np.linspace(0, 1, nseg + 1)[1:-1]]
        pts += arc
    e, s = pts[-1], pts[0]
    nseg = max(1, int(math.ceil(np.linalg.norm(s - e) / step)))
    pts += [e + f * (s - e) for f in np.linspace(0, 1, nseg + 1)[1:]]
    xy = np.array(pts)
    return np.column_stack([xy, np.full(len(xy), z)]), tol


@st.composite
def mixed_polylines(draw):
    """Random polylines of straight runs, planar arcs and helical turns (either
    way, any radius from below min_radius up), sampled coarsely or finely,
    with noise up to the tolerance, runs of exact and near duplicates (within
    1e-7 mm), and jumps; with random fitter settings. Returns (points, tol, kw)."""
    tol = draw(tolerances)
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    pos = rng.uniform(-50, 50, 3)
    heading = rng.uniform(-math.pi, math.pi)
    out = [pos]
    for _ in range(draw(st.integers(1, 6))):
        kind = draw(st.sampled_from(["line", "arc", "arc", "helix", "jump", "duplicates"]))
        n = draw(st.integers(2, 80))
        if kind == "line":
            length = draw(st.floats(0.001, 30.0))
            f = np.linspace(0, 1, n)[1:, None]
            d = np.array([math.cos(heading), math.sin(heading), draw(st.floats(-0.5, 0.5))])
            piece = out[-1] + f * length * d
        elif kind in ("arc", "helix"):
            r = draw(st.sampled_from([0.02, 0.3, 3.0, 40.0, 6000.0]))
            sweep = min(draw(st.floats(0.001, 2.5 * math.pi)), 60.0 / r) * draw(st.sampled_from([1.0, -1.0]))
            a = heading - math.copysign(math.pi / 2, sweep) + np.linspace(0, sweep, n)[1:]
            c = out[-1][:2] - r * np.array([math.cos(a[0] - sweep / (n - 1)), math.sin(a[0] - sweep / (n - 1))])
            pitch = draw(st.floats(-2.0, 2.0)) if kind == "helix" else 0.0
            piece = np.column_stack([c[0] + r * np.cos(a), c[1] + r * np.sin(a),
                                     out[-1][2] + pitch * np.abs(np.linspace(0, sweep, n)[1:])])
            heading += sweep
        elif kind == "jump":
            piece = out[-1] + rng.normal(size=(1, 3)) * draw(st.sampled_from([tol, 1.0, 20.0]))
        else:
            piece = out[-1] + rng.uniform(-1, 1, (n, 3)) * draw(st.sampled_from([0.0, 5e-8, 2e-7]))
        noise = draw(st.sampled_from([0.0, 0.3, 1.0])) * tol
        out.extend(piece + rng.uniform(-noise, noise, piece.shape) / math.sqrt(3))
    kw = dict(helical=draw(st.booleans()), arcs=draw(st.sampled_from([True, True, False])),
              merge_lines=draw(st.sampled_from([True, True, False])),
              min_radius=draw(st.sampled_from([0.05, 0.5])), max_radius=draw(st.sampled_from([5000.0, 50.0])),
              max_sweep=draw(st.sampled_from([DEFAULT_MAX_SWEEP, math.pi / 2, 0.3])))
    return np.array(out), tol, kw


COMMON = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow])


@settings(max_examples=70, **COMMON)
@given(noisy_arcs())
def test_noisy_arcs_within_tolerance(case):
    pts, tol = case
    check_fit(pts, tol)


@settings(max_examples=25, **COMMON)
@given(noisy_arcs())
def test_planar_only_and_lines_only(case):
    pts, tol = case
    check_fit(pts, tol, helical=False)
    check_fit(pts, tol, arcs=False)
    check_fit(pts, tol, merge_lines=False)


@settings(max_examples=70, **COMMON)
@given(random_walks())
def test_random_walks_within_tolerance(case):
    pts, tol = case
    check_fit(pts, tol)


@settings(max_examples=60, **COMMON)
@given(offset_loops())
def test_offset_loops_within_tolerance(case):
    pts, tol = case
    fit = check_fit(pts, tol)
    assert fit.element_count < len(fit.points) - 1 or len(fit.points) <= 3


@settings(max_examples=60, **COMMON)
@given(st.floats(0.5, 200.0), st.floats(0.2, 6.0 * math.pi), st.sampled_from([0.002, 0.005, 0.01]),
       st.floats(-3.0, 3.0))
def test_clean_arcs_become_few_arcs(r, sweep, tol, pitch):
    """A polygon cut from a circle or helix, sagitta within half the
    tolerance, is replaced by about one arc per max_sweep, each on the true
    circle (these can be metres long: checked analytically, not sampled)."""
    dth = 2 * math.acos(1 - 0.5 * tol / r)
    n = max(3, int(math.ceil(sweep / dth)) + 1)
    assume(n < 3000)
    a = np.linspace(0.0, sweep, n)
    pts = np.column_stack([r * np.cos(a), r * np.sin(a), pitch * a])
    fit = fit_polyline(pts, tol)
    assert fit.element_count <= math.ceil(sweep / DEFAULT_MAX_SWEEP) + 1
    for k in np.flatnonzero(~fit.is_arc):  # lines only where one is within tolerance
        s, e = fit.starts()[k], fit.ends[k]
        seg = fit.points[s:e + 1]
        d = seg[-1] - seg[0]
        t = np.clip((seg - seg[0]) @ d / (d @ d), 0, 1)
        assert np.linalg.norm(seg - seg[0] - t[:, None] * d, axis=1).max() <= tol
    assert fit.ccw[fit.is_arc].all()
    # every point of every fitted arc is within tolerance of the polygon,
    # which is within tol/2 of the true helix: so within 1.5 tol of the helix
    # (measured analytically on 2000 samples per arc, whatever its length)
    for k, (s, e) in enumerate(zip(fit.starts(), fit.ends)):
        if not fit.is_arc[k]:
            continue
        c = fit.centers[k]
        p0 = fit.points[s]
        rk = np.hypot(*(p0[:2] - c))
        f = np.linspace(0.0, 1.0, 2000)
        ang = math.atan2(p0[1] - c[1], p0[0] - c[0]) + fit.sweeps[k] * f
        q = np.column_stack([c[0] + rk * np.cos(ang), c[1] + rk * np.sin(ang)])
        z = p0[2] + (fit.points[e, 2] - p0[2]) * f
        rel = np.unwrap(np.arctan2(q[:, 1], q[:, 0]) - a[s])
        true_angle = a[s] + rel - 2 * math.pi * round(rel[0] / (2 * math.pi))
        dev = np.hypot(np.hypot(q[:, 0], q[:, 1]) - r, z - pitch * true_angle)
        assert dev.max() <= 1.5 * tol + 1e-9


@settings(max_examples=120, **COMMON)
@given(mixed_polylines())
def test_mixed_polylines_keep_the_contract(case):
    pts, tol, kw = case
    check_fit(pts, tol, max_samples=40000, **kw)


@settings(max_examples=100, **COMMON)
@given(st.integers(1, 40), st.integers(0, 2**32 - 1), st.sampled_from([0.0, 3e-8, 1e-7, 2e-7, 1.0]))
def test_dedupe_drops_consecutive_duplicates(n, seed, scale):
    """Near duplicates (within 1e-7 mm of the last kept vertex) go, the last
    vertex stays: checked against the rule written as a plain loop."""
    rng = np.random.default_rng(seed)
    pts = np.cumsum(rng.uniform(-1, 1, (n, 3)) * scale * (rng.random((n, 1)) < 0.7), axis=0)
    np.testing.assert_array_equal(dedupe(pts), expected_points(pts))
    fit = fit_polyline(pts, 0.01)
    np.testing.assert_array_equal(fit.points, expected_points(pts))
    check_contract(fit, pts, 0.01)


def test_fitting_is_deterministic():
    pts, tol, kw = np.cumsum(np.random.default_rng(5).normal(size=(3000, 3)) * 0.01, axis=0), 0.005, {}
    a, b = fit_polyline(pts, tol, **kw), fit_polyline(pts, tol, **kw)
    for name in ("points", "ends", "is_arc", "centers", "ccw", "sweeps"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_checker_catches_broken_fits():
    """The contract checker is not a test that cannot fail: each way of
    breaking a good fit trips it."""
    from dataclasses import replace

    a = np.linspace(0, 2.0, 60)
    arc = np.column_stack([10 * np.cos(a), 10 * np.sin(a), np.full(60, -1.0)])
    corner = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [2, 1, 0], [2, 2, 0]], dtype=float)
    good_arc, good_corner = fit_polyline(arc, 0.005), fit_polyline(corner, 0.005)
    check_contract(good_arc, arc, 0.005)
    check_contract(good_corner, corner, 0.005)
    assert good_arc.arc_count == 1 and good_corner.element_count == 2
    c = good_arc.centers[0]
    mid = 0.5 * (arc[0, :2] + arc[-1, :2])
    bisector = (mid - c) / np.linalg.norm(mid - c)  # the centre moves along it, equidistant from the ends
    moved = c + 0.1 * bisector
    u, v = arc[0, :2] - moved, arc[-1, :2] - moved
    moved_sweep = math.atan2(u[0] * v[1] - u[1] * v[0], u @ v)  # so that only the distances are wrong
    broken = [
        (arc, replace(good_arc, centers=moved[None], sweeps=np.array([moved_sweep]))),
        (arc, replace(good_arc, sweeps=good_arc.sweeps * 1.01)),
        (arc, replace(good_arc, ccw=~good_arc.ccw)),
        (arc, replace(good_arc, points=good_arc.points[::-1].copy())),
        (corner, replace(good_corner, ends=good_corner.ends[1:], is_arc=good_corner.is_arc[1:],
                         centers=good_corner.centers[1:], ccw=good_corner.ccw[1:], sweeps=good_corner.sweeps[1:])),
    ]
    for pts, fit in broken:
        with pytest.raises(AssertionError):
            check_contract(fit, pts, 0.005)
    with pytest.raises(AssertionError):
        check_contract(good_arc, arc, 0.005, arcs=False)
    with pytest.raises(AssertionError):
        check_contract(good_arc, arc, 0.005, min_radius=11.0)


def test_corner_is_not_rounded():
    """Three points on a circle but a sharp corner: the polyline's legs are far
    from that circle, so no arc replaces them."""
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0]], dtype=float)
    fit = check_fit(pts, 0.01)
    assert not fit.is_arc.any() and fit.element_count == 2


def test_collinear_points_merge():
    x = np.linspace(0, 100, 1001)
    pts = np.column_stack([x, 0.5 * x, -0.25 * x])
    fit = check_fit(pts, 0.001)
    assert fit.element_count == 1 and not fit.is_arc.any()


def test_doubling_back_is_kept():
    """A line that returns over itself is not merged into one segment."""
    pts = np.array([[0, 0, 0], [5, 0, 0], [2, 0, 0], [8, 0, 0]], dtype=float)
    fit = check_fit(pts, 0.01)
    assert fit.element_count == 3


def test_duplicates_and_single_points():
    pts = np.array([[1, 1, 1], [1, 1, 1], [2, 1, 1], [2, 1, 1]], dtype=float)
    fit = check_fit(pts, 0.01)
    assert len(fit.points) == 2 and fit.element_count == 1
    one = fit_polyline(np.array([[3.0, 4.0, 5.0]]), 0.01)
    assert one.element_count == 0 and one.sample().shape == (1, 3)


@pytest.mark.parametrize("bad, message", [
    (np.zeros((3, 2)), "needs .N, 3. points"),
    (np.array([[0, 0, 0], [np.nan, 0, 0]]), "point 1 is not finite"),
])
def test_bad_input(bad, message):
    with pytest.raises(ValueError, match=message):
        fit_polyline(bad, 0.01)


def test_bad_tolerance():
    with pytest.raises(ValueError, match="tolerance must be a positive"):
        fit_polyline(np.zeros((2, 3)), 0.0)
    with pytest.raises(ValueError, match="max_sweep"):
        fit_polyline(np.zeros((2, 3)), 0.01, max_sweep=7.0)
    with pytest.raises(ValueError, match=r"got -1e-05"):
        fit_polyline(np.zeros((2, 3)), -1e-5)
    with pytest.raises(ValueError, match=r"0 < min_radius <= max_radius, got 2.0, 1.0"):
        fit_polyline(np.zeros((2, 3)), 0.01, min_radius=2.0, max_radius=1.0)
