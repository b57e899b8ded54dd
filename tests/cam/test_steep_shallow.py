"""cam.steep_shallow: waterline on the walls, raster on the floors, in one toolpath.

The relief: a mesa with 80-degree walls on a floor that ramps gently (5.7 degrees) along X;
the mesa's top ramps the same way. Judged with drop-cutter: nothing cuts into the model; the
waterline points are on the contour; every floor point has a raster point within half a
stepover; every clearly steep part of the full waterline loops at each level is in the
toolpath, and no waterline pass runs along the gentle ramp.
"""
from __future__ import annotations

import numpy as np
import pytest

import intaglio_native as ig
from intaglio.cam import operations, steep_shallow, waterline
from intaglio.cam.cutters import engine_cutter
from intaglio.cam.operations import OperationInputs
from intaglio.cam.tools import Tool

BALL = Tool(name="ball", kind="BALL", diameter=4.0)
PARAMS = {"steep_angle": 45.0, "overlap": 10.0, "stepdown": 1.0, "stepover": 1.0, "sampling": 0.5,
          "tolerance": 0.01, "raster_angle": 0.0, "pattern": "ZIGZAG", "stock_to_leave": 0.0,
          "limit_depth": False, "min_z": -10.0, "max_z": 0.0,
          # the strategy's own geometry, in one layer (tests/cam/test_layers.py covers the layers)
          "max_depth_of_cut": 1000.0}


def relief():
    g = np.arange(81) * 0.5
    X, Y = np.meshgrid(g, g)
    r = np.maximum(np.abs(X - 20), np.abs(Y - 20))
    Z = np.clip((10 - r) * 6, 0, 6) + 0.1 * X
    ny, nx = Z.shape
    V = np.c_[X.ravel(), Y.ravel(), Z.ravel()]
    a = (np.arange(ny - 1)[:, None] * nx + np.arange(nx - 1)[None, :]).ravel()
    T = np.concatenate([np.c_[a, a + 1, a + nx + 1], np.c_[a, a + nx + 1, a + nx]])
    return V, T.astype(np.int64)


@pytest.fixture(scope="module")
def case():
    V, T = relief()
    [tp] = operations.compute("STEEP_SHALLOW", OperationInputs(vertices=V, triangles=T), BALL, PARAMS)
    return V, T, ig.Surface(V, T), engine_cutter(BALL), tp


# the slope step the operation uses for this tool and sampling: min(sampling / 2, radius / 10)
STEP = 0.2


def nearest(a, b, chunk=500):
    out = np.empty(len(a))
    for k in range(0, len(a), chunk):
        out[k:k + chunk] = np.min(np.linalg.norm(a[k:k + chunk, None, :] - b[None, :, :], axis=2), axis=1)
    return out


def split(tp):
    wl = [p for p in tp.passes if np.ptp(p.points[:, 2]) == 0]
    rs = [p for p in tp.passes if np.ptp(p.points[:, 2]) > 0]
    return wl, rs


def test_both_strategies_and_no_gouge(case):
    V, T, s, c, tp = case
    assert tp.kind == "STEEP_SHALLOW"
    assert operations.unavailable_reason("STEEP_SHALLOW") is None
    wl, rs = split(tp)
    assert wl and rs
    r = np.concatenate([p.points for p in rs])
    h = ig.drop_cutter(s, c, r[:, :2])
    assert np.all(r[:, 2] >= h - 1e-6), "a raster pass cuts into the model"
    for p in wl:
        # on the contour: the cutter touches at z a hair inside the loop and is clear a hair outside
        # (at the open mesh's border the height jumps: the cutter's side grazes the border edge)
        P = p.points[:, :2]
        tangent = np.roll(P, -1, axis=0) - np.roll(P, 1, axis=0)
        ok = np.linalg.norm(tangent, axis=1) > 0
        P, tangent = P[ok], tangent[ok] / np.linalg.norm(tangent[ok], axis=1)[:, None]
        right = np.c_[tangent[:, 1], -tangent[:, 0]]  # climb: the material is on the right
        z = p.points[0, 2]
        assert np.all(ig.drop_cutter(s, c, P - 1e-6 * right) <= z + 1e-5), "a waterline pass cuts in"
        assert np.all(ig.drop_cutter(s, c, P + 1e-6 * right) >= z - 1e-5), "a waterline pass is off the contour"
    # waterline first (top to bottom), then the raster
    kinds = [np.ptp(p.points[:, 2]) == 0 for p in tp.passes]
    assert kinds == sorted(kinds, reverse=True)


def test_floors_are_rastered(case):
    V, T, s, c, tp = case
    wl, rs = split(tp)
    raster_pts = np.concatenate([p.points for p in rs])[:, :2]
    X, Y = np.meshgrid(np.arange(0.3, 40, 0.7), np.arange(0.3, 40, 0.7))
    P = np.c_[X.ravel(), Y.ravel()]
    slope = steep_shallow.slope_degrees(s, c, P, STEP)
    floor = P[slope < 40.0]
    assert len(floor) > 1000
    d = nearest(floor, raster_pts)
    # passes are <= 1 mm apart and points <= 0.5 mm along them
    assert d.max() <= np.hypot(0.5, 0.25) + 1e-6


def test_walls_get_waterlines_and_the_ramp_does_not(case):
    V, T, s, c, tp = case
    wl, rs = split(tp)
    by_level = {}
    for p in wl:
        by_level.setdefault(float(p.points[0, 2]), []).append(p.points)
    levels = waterline.level_heights(float(V[:, 2].max()), float(V[:, 2].min()), 1.0)
    assert len(by_level) >= 6
    for z in levels:
        full = ig.waterline(s, c, z, 0.5, 0.01)
        if not full:
            continue
        pts = np.concatenate(full)[:, :2]
        slope = steep_shallow.slope_degrees(s, c, pts, STEP)
        steep = pts[slope > 55.0]
        gentle = pts[slope < 35.0]
        ours = np.concatenate(by_level.get(z, [np.zeros((0, 3))]))[:, :2]
        if len(steep):
            assert len(ours), f"no waterline at {z:g} though the wall is steep there"
            d = nearest(steep, ours)
            assert d.max() < 1e-6, f"steep wall at {z:g} missed by {d.max():g} mm"
        if len(gentle) and len(ours):
            d = nearest(gentle, ours)
            assert d.min() > 1e-6, f"a waterline runs along the gentle ramp at {z:g}"


def test_overlap_widens_both():
    V, T = relief()
    s = ig.Surface(V, T)
    counts = []
    for overlap in (0.0, 40.0):
        tp = steep_shallow.steep_shallow_finish(s, BALL, steep_angle=45.0, overlap=overlap, stepdown=1.0,
                                                stepover=1.0, sampling=0.5)
        wl, rs = split(tp)
        counts.append((sum(len(p.points) for p in wl), sum(len(p.points) for p in rs)))
    assert counts[1][0] > counts[0][0] and counts[1][1] > counts[0][1]


def test_thresholds_at_the_ends_and_bad_input():
    V, T = relief()
    s = ig.Surface(V, T)
    tp = steep_shallow.steep_shallow_finish(s, BALL, steep_angle=90.0, overlap=0.0, stepdown=1.0,
                                            stepover=1.0, sampling=0.5)
    wl, rs = split(tp)
    assert rs
    # only the cliffs are vertical: where the cutter's side meets the open mesh's border
    w = np.concatenate([p.points for p in wl])
    outside = (w[:, 0] < 0) | (w[:, 0] > 40) | (w[:, 1] < 0) | (w[:, 1] > 40)
    assert outside.all()
    tp = steep_shallow.steep_shallow_finish(s, BALL, steep_angle=0.0, overlap=0.0, stepdown=1.0,
                                            stepover=1.0, sampling=0.5)
    wl, rs = split(tp)
    assert wl and not rs  # the ramp tilts everything
    with pytest.raises(ValueError, match="steep_angle"):
        steep_shallow.steep_shallow_finish(s, BALL, steep_angle=100.0)
    with pytest.raises(ValueError, match="overlap"):
        steep_shallow.steep_shallow_finish(s, BALL, overlap=-1.0)
    token = ig.CancelToken()
    token.cancel()
    with pytest.raises(ig.Cancelled):
        steep_shallow.steep_shallow_finish(s, BALL, cancel=token)
