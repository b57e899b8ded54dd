"""Arc fitter: property tests (hypothesis) that the fitted lines and arcs stay
within tolerance of every original point and of the original polyline, both
ways, and invariants of the fitted elements."""
from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from cam.arcfit import DEFAULT_MAX_SWEEP, FittedPath, dedupe, fit_polyline

MIN_RADIUS = 0.05


def sample_step(tol):
    return max(tol / 3.0, 0.001)


def sampling_slack(tol):
    # chords between arc samples sag inside the arc by at most step^2 / (8 r)
    return sample_step(tol) ** 2 / (8 * MIN_RADIUS) + 1e-9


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


def check_fit(pts, tol, **kw):
    fit = fit_polyline(pts, tol, **kw)
    P = fit.points
    np.testing.assert_array_equal(P, dedupe(pts))
    # elements chain the vertices in order, first to last
    if len(P) > 1:
        assert fit.ends[-1] == len(P) - 1
        assert (np.diff(np.concatenate([[0], fit.ends])) > 0).all()
    starts = fit.starts()
    for k in np.flatnonzero(fit.is_arc):
        s, e = P[starts[k]], P[fit.ends[k]]
        c = fit.centers[k]
        r0, r1 = np.hypot(*(s[:2] - c)), np.hypot(*(e[:2] - c))
        assert abs(r0 - r1) <= 1e-9 * max(1.0, r0)
        assert MIN_RADIUS <= r0 <= 5000.0
        assert 0 < fit.sweeps[k] <= DEFAULT_MAX_SWEEP + 1e-12
        if not kw.get("helical", True):
            assert abs(s[2] - e[2]) <= 1e-9
    if not kw.get("arcs", True):
        assert not fit.is_arc.any()
    step = sample_step(tol)
    limit = tol + sampling_slack(tol)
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
