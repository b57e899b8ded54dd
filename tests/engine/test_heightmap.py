"""intaglio_native.HeightMap: the stock as a height field of column tops.

Checked against a numpy reference written here, not against the engine:
for every column and move, the lowest height the cutter reaches over the
move is found by dense sampling of the tip position followed by a vectorised
golden-section search in the best bracket (the profiles are written out
here per kind, independent of the engine's profile_height; a kind the test
does not know is sampled through its own profile_height). The engine must
never be below the reference minimum (it would show less material than is
left) and at most 1e-6 mm above it. Also: drop() against a brute-force max,
order and thread independence, bad input, cancel.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import intaglio_native as ig


def profile(cutter, d):
    """Height of the cutter's lower surface above its tip at distance d (numpy, per kind)."""
    d = np.asarray(d, dtype=np.float64)
    R = cutter.radius
    if cutter.kind == "FLAT":
        return np.zeros_like(d)
    if cutter.kind in ("BALL", "BULL"):
        r = R if cutter.kind == "BALL" else cutter.corner_radius
        u = np.maximum(d - (R - r), 0.0)
        return r - np.sqrt(np.maximum(r * r - u * u, 0.0))
    if cutter.kind == "V":
        return d / math.tan(math.radians(cutter.angle) / 2)
    return np.vectorize(cutter.profile_height)(d)  # a kind this test does not know yet


def reference_cut(heights, xs, ys, bottom, cutter, path, samples=64, iterations=60):
    """Column tops after cutting `path` (numpy). Per move and column: the interval of tip
    positions within the cutter's radius (solved exactly), dense samples on it, then golden
    section in the best sample's bracket."""
    H = heights.copy()
    X, Y = np.meshgrid(xs, ys)
    R = cutter.radius
    pts = np.asarray(path, dtype=np.float64)
    moves = [(pts[0], pts[0])] if len(pts) == 1 else list(zip(pts[:-1], pts[1:]))
    for a, b in moves:
        v = b - a
        px, py = X.ravel() - a[0], Y.ravel() - a[1]
        A = v[0] ** 2 + v[1] ** 2
        if A < 1e-24:
            near = np.hypot(px, py) <= R
            t0 = t1 = np.zeros(near.sum())
            a = a.copy()
            a[2] = min(a[2], b[2])
            v = np.zeros(3)
        else:
            B = px * v[0] + py * v[1]
            C = px ** 2 + py ** 2 - R * R
            disc = B * B - A * C
            near = disc >= -1e-9 * max(A, 1.0)  # tangent columns count (rounding)
            sq = np.sqrt(np.maximum(disc, 0.0))
            t0 = np.clip((B - sq) / A, 0.0, 1.0)
            t1 = np.clip((B + sq) / A, 0.0, 1.0)
            near &= (B + sq) / A >= -1e-12
            near &= (B - sq) / A <= 1.0 + 1e-12
            t0, t1 = t0[near], t1[near]
        qx, qy = px[near], py[near]

        def z_at(t):
            rho = np.hypot(qx - t * v[0], qy - t * v[1])
            return a[2] + t * v[2] + profile(cutter, np.minimum(rho, R))

        ts = t0[None, :] + (t1 - t0)[None, :] * np.linspace(0.0, 1.0, samples + 1)[:, None]
        zs = np.stack([z_at(t) for t in ts])
        k = np.argmin(zs, axis=0)
        best = zs[k, np.arange(len(qx))]
        lo = ts[np.maximum(k - 1, 0), np.arange(len(qx))]
        hi = ts[np.minimum(k + 1, samples), np.arange(len(qx))]
        g = 0.6180339887498949
        x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
        f1, f2 = z_at(x1), z_at(x2)
        for _ in range(iterations):
            left = f1 <= f2
            hi = np.where(left, x2, hi)
            lo = np.where(left, lo, x1)
            nx1 = np.where(left, hi - g * (hi - lo), x2)
            nx2 = np.where(left, x1, lo + g * (hi - lo))
            fn = z_at(np.where(left, nx1, nx2))
            f1, f2 = np.where(left, fn, f2), np.where(left, f1, fn)
            x1, x2 = nx1, nx2
        best = np.minimum(best, np.minimum(f1, f2))
        flat = H.ravel()
        idx = np.flatnonzero(near)
        flat[idx] = np.maximum(np.minimum(flat[idx], best), bottom)
        H = flat.reshape(H.shape)
    return H


CUTTERS = [
    ig.FlatCutter(3.0, 10.0),
    ig.BallCutter(3.0, 10.0),
    ig.BullCutter(4.0, 0.8, 10.0),
    ig.VCutter(4.0, 60.0, 10.0),
]


def random_path(rng, n, lo, hi):
    """A path wandering inside the box, with level, sloped, steep and vertical moves."""
    p = [rng.uniform(lo, hi)]
    for k in range(n - 1):
        step = rng.normal(0.0, 1.5, 3)
        if k % 5 == 3:
            step[:2] = 0.0  # vertical
        if k % 5 == 1:
            step[2] = 0.0  # level
        if k % 7 == 2:
            step[2] *= 4.0  # steep
        p.append(np.clip(p[-1] + step, lo, hi))
    return np.array(p)


@pytest.mark.parametrize("cutter", CUTTERS, ids=lambda c: c.kind)
def test_cut_matches_reference(cutter):
    rng = np.random.default_rng(7)
    hm = ig.HeightMap((0, 0, -10), (20, 16, 0), 0.25)
    path = random_path(rng, 40, np.array([2.0, 2.0, -9.0]), np.array([18.0, 14.0, 1.0]))
    ref = reference_cut(hm.heights, hm.x, hm.y, -10.0, cutter, path)
    hm.cut(cutter, path)
    diff = hm.heights - ref
    assert diff.min() >= -1e-9, f"engine below the reference by {-diff.min():.3g} mm (shows too little material)"
    assert diff.max() <= 1e-6, f"engine above the reference by {diff.max():.3g} mm"
    assert (ref < 0).any(), "the path must cut something"


@pytest.mark.parametrize("cutter", CUTTERS, ids=lambda c: c.kind)
def test_single_point_and_order(cutter):
    hm = ig.HeightMap((0, 0, -5), (10, 10, 0), 0.1)
    hm.cut(cutter, np.array([[5.0, 5.0, -2.0]]))
    X, Y = np.meshgrid(hm.x, hm.y)
    rho = np.hypot(X - 5, Y - 5)
    expect = np.where(rho <= cutter.radius, np.maximum(-2.0 + profile(cutter, np.minimum(rho, cutter.radius)), -5), 0.0)
    expect = np.minimum(expect, 0.0)
    # (a ball's rim is vertical: one ulp of distance there is ~1e-8 mm of height)
    clear = np.abs(rho - cutter.radius) > 1e-9  # columns on the rim go either way by rounding
    assert np.abs(hm.heights - expect)[clear].max() <= 1e-7
    # a minimum over moves: order and splitting into calls do not matter, nor threads
    rng = np.random.default_rng(3)
    path = random_path(rng, 30, np.array([1.0, 1.0, -4.0]), np.array([9.0, 9.0, 0.5]))
    a = ig.HeightMap((0, 0, -5), (10, 10, 0), 0.1)
    a.cut(cutter, path, threads=1)
    b = ig.HeightMap((0, 0, -5), (10, 10, 0), 0.1)
    b.cut(cutter, [path[15:], path[:16]], threads=3)
    assert np.array_equal(a.heights, b.heights)


@pytest.mark.parametrize("cutter", CUTTERS, ids=lambda c: c.kind)
def test_drop_is_the_brute_force_max(cutter):
    rng = np.random.default_rng(11)
    hm = ig.HeightMap((0, 0, -6), (12, 10, 0), 0.2)
    hm.heights = rng.uniform(-6, 0, (hm.y.size, hm.x.size))
    xy = np.column_stack([rng.uniform(-2, 14, 200), rng.uniform(-2, 12, 200)])
    got = hm.drop(cutter, xy)
    X, Y, H = *np.meshgrid(hm.x, hm.y), hm.heights
    for q, z in zip(xy, got):
        rho = np.hypot(X - q[0], Y - q[1])
        inside = rho <= cutter.radius
        want = (H - profile(cutter, np.minimum(rho, cutter.radius)))[inside].max() if inside.any() else -np.inf
        assert z == pytest.approx(want, abs=1e-12)
    assert np.array_equal(got, hm.drop(cutter, xy, threads=1))
    # spread: every column's material reaches one spacing around it (a box of half-size dx, dy)
    spread = hm.drop(cutter, xy, spread=True)
    dx, dy = hm.x[1] - hm.x[0], hm.y[1] - hm.y[0]
    for q, z in zip(xy[:50], spread[:50]):
        rho = np.hypot(np.maximum(np.abs(X - q[0]) - dx, 0), np.maximum(np.abs(Y - q[1]) - dy, 0))
        inside = rho <= cutter.radius
        want = (H - profile(cutter, np.minimum(rho, cutter.radius)))[inside].max() if inside.any() else -np.inf
        assert z == pytest.approx(want, abs=1e-12)
    assert np.all(spread >= got)


def test_sample_and_bottom():
    hm = ig.HeightMap((0, 0, -2), (4, 4, 0), 1.0)
    assert hm.heights.shape == (5, 5)
    hm.cut(ig.FlatCutter(2.0, 5.0), np.array([[2.0, 2.0, -5.0]]))  # through the bottom
    assert hm.heights.min() == -2.0
    assert hm.sample(np.array([[2.0, 2.0], [2.5, 2.0], [-9.0, 0.0]])).tolist() == [-2.0, -2.0, 0.0]


def test_bad_input_and_cancel():
    with pytest.raises(ValueError, match="max x"):
        ig.HeightMap((0, 0, -1), (0, 5, 0), 0.1)
    with pytest.raises(ValueError, match="top"):
        ig.HeightMap((0, 0, 0), (5, 5, 0), 0.1)
    with pytest.raises(ValueError, match="resolution"):
        ig.HeightMap((0, 0, -1), (5, 5, 0), 0.0)
    with pytest.raises(ValueError, match="too many columns"):
        ig.HeightMap((0, 0, -1), (1e5, 1e5, 0), 1e-3)
    hm = ig.HeightMap((0, 0, -1), (5, 5, 0), 0.1)
    with pytest.raises(ValueError, match="path 0 point 1 is not finite"):
        hm.cut(ig.BallCutter(1.0, 5.0), np.array([[1.0, 1.0, 0.0], [np.nan, 1.0, 0.0]]))
    with pytest.raises(ValueError, match=r"shape \(N, 3\)"):
        hm.cut(ig.BallCutter(1.0, 5.0), np.zeros((3, 2)))
    token = ig.CancelToken()
    token.cancel()
    with pytest.raises(ig.Cancelled):
        hm.cut(ig.BallCutter(1.0, 5.0), np.array([[1.0, 1.0, 0.0], [4.0, 4.0, -1.0]]), cancel=token)
