"""cam.raster: raster finish passes, refinement, boundary, stock to leave, clamps; cam.cutters."""
from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, Polygon

import intaglio_native as ig
from intaglio.cam import cutters, raster
from intaglio.cam.operations import OperationInputs
from intaglio.cam.tools import Tool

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

BALL = Tool(name="ball", kind="BALL", diameter=6.0)
FLAT = Tool(name="flat", kind="FLAT", diameter=4.0)
BULL = Tool(name="bull", kind="BULL", diameter=6.0, corner_radius=1.0)
VBIT = Tool(name="v", kind="V", diameter=6.0, angle=60.0)
TAPERED = Tool(name="taper", kind="TAPERED", diameter=6.0, tip_radius=0.5, taper_angle=10.0)


def plane(z0=2.0, gx=0.0, gy=0.0, size=40.0):
    V = np.array([[0, 0, 0], [size, 0, 0], [size, size, 0], [0, size, 0.0]])
    V[:, 2] = z0 + gx * V[:, 0] + gy * V[:, 1]
    return V, np.array([[0, 1, 2], [0, 2, 3]])


def bump(n=61, size=40.0, height=8.0):
    x = np.linspace(0, size, n)
    X, Y = np.meshgrid(x, x)
    Z = height * np.exp(-((X - size / 2) ** 2 + (Y - size / 2) ** 2) / (2 * (size / 8) ** 2))
    V = np.stack([X.ravel(), Y.ravel(), Z.ravel()], 1)
    I, J = np.meshgrid(np.arange(n - 1), np.arange(n - 1))
    a = (J * n + I).ravel()
    T = np.concatenate([np.stack([a, a + 1, a + n + 1], 1), np.stack([a, a + n + 1, a + n], 1)])
    return V, T


def all_points(tp):
    return np.concatenate([p.points for p in tp.passes])


def test_engine_cutter_shapes():
    c = cutters.engine_cutter(BALL)
    assert isinstance(c, ig.BallCutter) and c.diameter == 6.0 and c.length == 20.0
    c = cutters.engine_cutter(BULL)
    assert isinstance(c, ig.BullCutter) and c.corner_radius == 1.0
    c = cutters.engine_cutter(VBIT)
    assert isinstance(c, ig.VCutter) and c.angle == pytest.approx(60.0)
    assert isinstance(cutters.engine_cutter(FLAT), ig.FlatCutter)
    c = cutters.engine_cutter(TAPERED)
    assert isinstance(c, ig.TaperedBallCutter) and (c.diameter, c.tip_radius, c.length) == (6.0, 0.5, 20.0)
    assert c.taper_angle == pytest.approx(10.0)
    grown, lift = cutters.offset_cutter(TAPERED, 0.3)
    assert isinstance(grown, ig.TaperedBallCutter) and lift == 0.3
    assert (grown.diameter, grown.tip_radius, grown.length) == (6.6, pytest.approx(0.8), 20.3)
    assert grown.taper_angle == pytest.approx(10.0)
    with pytest.raises(ValueError, match="tool 'taper': taper angle per side"):
        cutters.engine_cutter(Tool(name="taper", kind="TAPERED", diameter=6.0, taper_angle=95.0))
    with pytest.raises(ValueError, match="corner radius"):
        cutters.engine_cutter(Tool(kind="BULL", diameter=4.0, corner_radius=3.0))
    with pytest.raises(ValueError, match="stock to leave"):
        cutters.offset_cutter(BALL, -0.1)


def test_level_plane_passes_cover_the_stock():
    V, T = plane(2.0)
    tp = raster.raster_finish((V, T), BALL, stepover=1.5, sampling=0.7, stock=(5, 5, 35, 25))
    assert tp.kind == "RASTER" and len(tp.passes) == 15  # 20 mm / 1.5 -> 14 gaps, 15 lines
    pts = all_points(tp)
    np.testing.assert_allclose(pts[:, 2], 2.0, atol=1e-12)
    assert pts[:, 0].min() >= 5 - 1e-6 and pts[:, 0].max() <= 35 + 1e-6
    assert pts[:, 1].min() >= 5 - 1e-6 and pts[:, 1].max() <= 25 + 1e-6
    ys = sorted({round(p.points[0, 1], 6) for p in tp.passes})
    assert np.diff(ys).max() <= 1.5 + 1e-9
    for p in tp.passes:
        assert np.diff(p.points[:, 0] if p.points[0, 0] < p.points[-1, 0] else -p.points[:, 0]).max() <= 0.7 + 1e-9
    # zig-zag alternates
    d = [np.sign(p.points[-1, 0] - p.points[0, 0]) for p in tp.passes]
    assert d == [1, -1] * 7 + [1]
    one = raster.raster_finish((V, T), BALL, stepover=1.5, sampling=0.7, stock=(5, 5, 35, 25), pattern="ONE_WAY")
    assert all(p.points[-1, 0] > p.points[0, 0] for p in one.passes)
    assert tp.safe_z == pytest.approx(7.0)


def test_angle_turns_the_passes():
    V, T = plane(0.0, gx=0.1)
    tp = raster.raster_finish((V, T), FLAT, stepover=2.0, sampling=0.5, angle=30.0, stock=(5, 5, 35, 35),
                              pattern="ONE_WAY")
    for p in tp.passes:
        d = np.diff(p.points[:, :2], axis=0)
        d = d / np.linalg.norm(d, axis=1)[:, None]
        np.testing.assert_allclose(d, np.tile([math.cos(math.radians(30)), math.sin(math.radians(30))], (len(d), 1)),
                                   atol=1e-9)
    # a tilted plane is straight: refinement adds nothing
    for p in tp.passes:
        length = np.linalg.norm(p.points[-1, :2] - p.points[0, :2])
        assert len(p.points) == math.ceil(length / 0.5 - 1e-9) + 1


def test_refinement_meets_tolerance_or_min_spacing():
    V, T = bump()
    s = ig.Surface(V, T)
    tol, samp, mins = 0.005, 2.0, 0.05
    tp = raster.raster_finish(s, BALL, stepover=3.0, sampling=samp, tolerance=tol, min_spacing=mins,
                              stock=(0, 0, 40, 40))
    coarse = sum(math.ceil(40 / samp) + 1 for _ in tp.passes)
    assert tp.point_count > 1.5 * coarse  # the bump needed more points than the plain sampling
    cutter = cutters.engine_cutter(BALL)
    for p in tp.passes:
        a, b = p.points[:-1], p.points[1:]
        mid = 0.5 * (a + b)
        zm = ig.drop_cutter(s, cutter, mid[:, :2], floor=float(V[:, 2].min()))
        seg = np.linalg.norm(b[:, :2] - a[:, :2], axis=1)
        ok = (np.abs(zm - mid[:, 2]) <= tol) | (seg * 0.5 < mins)
        assert ok.all()
        assert seg.min() >= mins - 1e-9
        assert seg.max() <= samp + 1e-9
    # no gouge at the points themselves: the dense-sample invariant
    pts = all_points(tp)
    grid = ref.SampleGrid(ref.dense_samples(V, T, 0.1), 3.0)
    assert ref.gouge_depths(cutter, grid, pts[::7, :2], pts[::7, 2]).max() <= 1e-9


def test_boundary_with_hole_splits_passes():
    V, T = plane(1.0, size=60.0)
    outer = np.array([[10, 10], [50, 10], [50, 50], [10, 50.0]])
    hole = np.array([[25, 25], [35, 25], [35, 35], [25, 35.0]])[::-1]
    tp = raster.raster_finish((V, T), FLAT, stepover=1.0, sampling=1.0, boundary=[outer, hole],
                              stock=(0, 0, 60, 60), link=False)
    assert not any(p.linked for p in tp.passes)
    region = Polygon(outer, [hole])
    pts = all_points(tp)
    inside = shapely.contains_xy(region.buffer(1e-6), pts[:, 0], pts[:, 1])
    assert inside.all()
    assert not shapely.contains_xy(Polygon(hole).buffer(-1e-6), pts[:, 0], pts[:, 1]).any()
    # lines through the hole give two passes each, the others one
    by_line: dict[float, int] = {}
    for p in tp.passes:
        y = round(float(p.points[0, 1]), 6)
        by_line[y] = by_line.get(y, 0) + 1
    assert sum(1 for y, n in by_line.items() if 25 < y < 35 and n == 2) >= 9
    assert all(n == 1 for y, n in by_line.items() if y < 24.9 or y > 35.1)
    # the passes end on the outline (cut off there, not short of it)
    ends = np.concatenate([p.points[[0, -1], :2] for p in tp.passes])
    dist = np.array([region.exterior.distance(Point(e)) if region.exterior.distance(Point(e)) < 1e-3
                     else min(region.exterior.distance(Point(e)), region.interiors[0].distance(Point(e)))
                     for e in ends])
    assert dist.max() < 1e-5


def _distance_to_tool(tool: Tool, samples: np.ndarray, tip: np.ndarray) -> np.ndarray:
    """Distance from each surface sample to the tool solid (profile + cylinder above) at tip."""
    R = tool.radius
    q = samples - tip
    rho = np.hypot(q[:, 0], q[:, 1])
    h = q[:, 2]
    if tool.kind == "BALL":
        # sphere of radius R centred R above the tip, cylinder of radius R above the centre
        zc = h - R
        return np.where(zc >= 0, np.maximum(rho - R, 0), np.maximum(np.hypot(rho, zc) - R, 0))
    if tool.kind == "FLAT":
        dr = np.maximum(rho - R, 0)
        dz = np.maximum(-h, 0)
        return np.hypot(dr, dz)
    if tool.kind == "TAPERED":
        # the solid: points within the tip radius of the sharp cone (apex at the tip
        # ball's centre, half angle the taper), and within R of the axis
        r, a = tool.tip_radius, math.radians(tool.taper_angle)
        w = h - r
        beside = rho * math.sin(a) + w * math.cos(a) > 0  # nearest to the cone's flank, not its apex
        cone = np.where(beside, rho * math.cos(a) - w * math.sin(a), np.hypot(rho, w))
        grown = np.maximum(cone - r, 0)  # distance to the cone grown by r
        # its nearest point lies beyond the shank's radius: then the shank's edge and side are nearest
        foot_rho = np.where(beside, rho - grown * math.cos(a), rho * (1 - grown / np.maximum(grown + r, 1e-300)))
        top = r - r / math.sin(a) + R / math.tan(a)  # where the flank meets the shank
        shank = np.hypot(np.maximum(rho - R, 0), np.maximum(top - h, 0))
        return np.where(foot_rho <= R, grown, shank)
    raise NotImplementedError(tool.kind)


@pytest.mark.parametrize("tool", [BALL, FLAT, TAPERED], ids=["ball", "flat", "tapered"])
def test_stock_to_leave_keeps_that_distance(tool):
    V, T = bump(n=41, height=6.0)
    leave = 0.5
    tp = raster.raster_finish((V, T), tool, stepover=2.5, sampling=0.8, tolerance=0.01, stock=(4, 4, 36, 36),
                              stock_to_leave=leave)
    pts = all_points(tp)[::3]
    samples = ref.dense_samples(V, T, 0.08)
    grid = ref.SampleGrid(samples, tool.radius + leave + 0.5)
    dmin = np.empty(len(pts))
    for i, p in enumerate(pts):
        s = grid.under(p[0], p[1])
        dmin[i] = _distance_to_tool(tool, s, p).min()
    # never closer than `leave`, and touching the grown surface (to sampling accuracy) where it rests on it
    assert dmin.min() >= leave - 1e-6
    assert np.median(dmin) <= leave + 0.01
    # without leave: the same tool touches (distance 0)
    tp0 = raster.raster_finish((V, T), tool, stepover=2.5, sampling=0.8, stock=(4, 4, 36, 36))
    assert all_points(tp0)[:, 2].mean() < pts[:, 2].mean()


def test_v_stock_to_leave_is_never_less():
    V, T = bump(n=41, height=6.0)
    leave = 0.3
    tp = raster.raster_finish((V, T), VBIT, stepover=3.0, sampling=1.0, stock=(6, 6, 34, 34), stock_to_leave=leave)
    pts = all_points(tp)
    # the V tool's solid: cone of half angle 30 degrees plus a cylinder of radius 3 above its top
    samples = ref.dense_samples(V, T, 0.08)
    grid = ref.SampleGrid(samples, 3.0 + leave + 0.5)
    half = math.radians(30.0)
    for p in pts[::5]:
        s = grid.under(p[0], p[1]) - p
        rho, h = np.hypot(s[:, 0], s[:, 1]), s[:, 2]
        # distance to the cone surface (point outside the cone below its flank)
        # signed distance to the (infinite) cone: negative inside; nearest the apex
        # when below the apex's normal cone. The real solid is inside the
        # infinite cone, so this distance is never more than the real one.
        t = rho * math.cos(half) - h * math.sin(half)
        d = np.where(h <= -rho * math.tan(half), np.hypot(rho, h), t)
        below_top = (h < 3.0 / math.tan(half)) & (rho <= 3.0)
        assert below_top.sum() > 10
        assert np.all(d[below_top] >= leave - 1e-6)


def test_min_and_max_z_clamp():
    V, T = bump(height=8.0)
    tp = raster.raster_finish((V, T), BALL, stepover=4.0, sampling=1.0, min_z=1.0, max_z=5.0)
    pts = all_points(tp)
    assert pts[:, 2].min() == pytest.approx(1.0) and pts[:, 2].max() == pytest.approx(5.0)
    with pytest.raises(ValueError, match="min_z 5 mm is above max_z 1 mm"):
        raster.raster_finish((V, T), BALL, stepover=4.0, min_z=5.0, max_z=1.0)


def test_bad_input_is_named():
    V, T = plane()
    with pytest.raises(ValueError, match="stepover must be positive"):
        raster.raster_finish((V, T), BALL, stepover=0.0)
    with pytest.raises(ValueError, match="unknown pattern 'SPIRAL'"):
        raster.raster_finish((V, T), BALL, stepover=1.0, pattern="SPIRAL")
    with pytest.raises(ValueError, match="boundary loop 0 has 2 distinct points"):
        raster.raster_finish((V, T), BALL, stepover=1.0, boundary=[np.array([[0, 0], [1, 1.0]])])
    with pytest.raises(ValueError, match="boundary loop 1 point 2 is not finite"):
        raster.raster_finish((V, T), BALL, stepover=1.0,
                             boundary=[np.array([[0, 0], [1, 0], [1, 1.0]]), np.array([[0, 0], [1, 0], [np.nan, 1]])])
    with pytest.raises(ValueError, match="safe_z 1 mm is not above the highest cut point 2 mm"):
        raster.raster_finish((V, T), BALL, stepover=5.0, safe_z=1.0)
    with pytest.raises(ValueError, match="stock rectangle .* is empty"):
        raster.raster_finish((V, T), BALL, stepover=1.0, stock=(5, 5, 5, 10))
    with pytest.raises(ValueError, match="sampling must be finite"):
        raster.raster_finish((V, T), BALL, stepover=1.0, sampling=math.nan)


def test_progress_and_cancel_pass_through():
    V, T = bump(n=201)
    seen = []
    raster.raster_finish((V, T), BULL, stepover=0.5, sampling=0.1, progress=lambda f: seen.append(f) or True)
    assert seen and max(seen) <= 1.0 and seen == sorted(seen)
    token = ig.CancelToken()
    token.cancel()
    with pytest.raises(ig.Cancelled):
        raster.raster_finish((V, T), BULL, stepover=0.5, sampling=0.1, cancel=token)


def test_operation_adapter():
    V, T = bump()
    inputs = OperationInputs(vertices=V, triangles=T.astype(np.int32),
                             stock_min=np.array([5.0, 5.0, -1.0]), stock_max=np.array([35.0, 35.0, 10.0]))
    params = {"stepover": 2.0, "sampling": 0.5, "tolerance": 0.01, "raster_angle": 90.0, "pattern": "ONE_WAY",
              "stock_to_leave": 0.0, "limit_depth": True, "min_z": 0.5, "max_z": 6.0}
    tp = raster.raster_operation(inputs, BALL, params)
    pts = all_points(tp)
    assert pts[:, 2].min() >= 0.5 - 1e-12 and pts[:, 2].max() <= 6.0 + 1e-12
    # the axis stays within the tool's radius of the stock (it cuts up to its radius beyond it)
    assert pts[:, 0].min() >= 5 - BALL.radius - 1e-6 and pts[:, 0].max() <= 35 + BALL.radius + 1e-6
    assert pts[:, 0].min() < 5 - 0.5 * BALL.radius
    # at 90 degrees the lines follow each other towards -X; climb (the default) keeps them on the right
    assert all(p.points[-1, 1] < p.points[0, 1] for p in tp.passes)
    conventional = raster.raster_operation(inputs, BALL, dict(params, climb=False))
    assert all(p.points[-1, 1] > p.points[0, 1] for p in conventional.passes)


def test_boundary_alone_may_reach_past_the_mesh():
    V, T = plane(1.0, size=20.0)
    loop = np.array([[-5, -5], [25, -5], [25, 25], [-5, 25.0]])
    tp = raster.raster_finish((V, T), FLAT, stepover=2.0, sampling=1.0, boundary=[loop], min_z=-3.0,
                              off_model="FLOOR")
    pts = all_points(tp)
    assert pts[:, 0].min() == pytest.approx(-5.0) and pts[:, 1].max() == pytest.approx(25.0, abs=1e-5)
    # FLOOR: off the mesh by more than the radius (2 mm) the tool goes down to min_z (the floor)
    off = np.hypot(pts[:, 0] - np.clip(pts[:, 0], 0, 20), pts[:, 1] - np.clip(pts[:, 1], 0, 20))
    assert np.all(pts[off > 2 + 1e-9, 2] == -3.0) and np.all(pts[off <= 2, 2] == 1.0)
    assert (off > 2 + 1e-9).sum() > 50


@pytest.mark.parametrize("mode", ["SKIP", "STOCK_TOP"])
def test_off_model_skip_and_stock_top(mode):
    """SKIP (the default) never goes where no triangle is under the cutter; STOCK_TOP stays at the top."""
    V, T = plane(1.0, size=20.0)
    loop = np.array([[-5, -5], [25, -5], [25, 25], [-5, 25.0]])
    kw = {} if mode == "SKIP" else {"off_model": mode, "stock_top": 4.0}
    tp = raster.raster_finish((V, T), FLAT, stepover=2.0, sampling=1.0, boundary=[loop], **kw)
    pts = all_points(tp)
    off = np.hypot(pts[:, 0] - np.clip(pts[:, 0], 0, 20), pts[:, 1] - np.clip(pts[:, 1], 0, 20))
    s = ig.Surface(V, T)
    under = np.isfinite(ig.drop_cutter(s, ig.FlatCutter(4.0, 10.0), pts[:, :2]))
    if mode == "SKIP":
        assert under.all() and np.all(pts[:, 2] == 1.0)
        assert off.max() <= 2 + 1e-6 and off.max() > 1.9  # up to the model's edge, found by refinement
    else:
        assert np.all(pts[~under, 2] == 4.0) and np.all(pts[under, 2] == 1.0) and (~under).sum() > 50
    with pytest.raises(ValueError, match="off_model"):
        raster.raster_finish((V, T), FLAT, stepover=2.0, boundary=[loop], off_model="DOWN")


def test_zigzag_links_follow_the_surface_inside_the_region():
    V, T = bump(n=41, height=6.0)
    tp = raster.raster_finish((V, T), BALL, stepover=1.0, sampling=0.5, stock=(2, 2, 38, 38))
    assert not tp.passes[0].linked and all(p.linked for p in tp.passes[1:])
    cutter = cutters.engine_cutter(BALL)
    s = ig.Surface(V, T)
    for prev, p in zip(tp.passes, tp.passes[1:]):
        # the link runs along the stock edge from the previous end to this line
        joined = np.concatenate([prev.points[-1:], p.points])
        step = np.linalg.norm(np.diff(joined[:, :2], axis=0), axis=1)
        assert step.max() <= 0.5 + 1e-9
        lead = p.points[:np.argmax(np.abs(np.diff(p.points[:, 0])) > 1e-9) + 1]
        assert np.allclose(lead[:, 0], prev.points[-1, 0])
        # and its points are dropped heights (the link cuts like a pass)
        np.testing.assert_allclose(lead[:, 2], ig.drop_cutter(s, cutter, lead[:, :2], floor=0.0), atol=1e-12)
    one = raster.raster_finish((V, T), BALL, stepover=1.0, sampling=0.5, stock=(2, 2, 38, 38), pattern="ONE_WAY")
    assert not any(p.linked for p in one.passes)


def test_links_stay_out_of_holes():
    V, T = plane(1.0, size=60.0)
    outer = np.array([[10, 10], [50, 10], [50, 50], [10, 50.0]])
    hole = np.array([[20, 20], [40, 20], [40, 40], [20, 40.0]])
    tp = raster.raster_finish((V, T), FLAT, stepover=1.5, sampling=1.0, boundary=[outer, hole], angle=20.0)
    region = Polygon(outer, [hole]).buffer(1e-5)
    linked = [p for p in tp.passes if p.linked]
    assert len(linked) > 10 and len(linked) < len(tp.passes) - 1
    for p in linked:
        assert shapely.contains_xy(region, p.points[:, 0], p.points[:, 1]).all()


def test_no_room_for_a_pass_says_why():
    # a boundary beside the stock: no line of the raster lies in both
    V, T = plane(1.0, size=20.0)
    far = np.array([[50.0, 50.0], [60.0, 50.0], [60.0, 60.0], [50.0, 60.0]])
    inputs = OperationInputs(vertices=V, triangles=T.astype(np.int32), boundary=[far],
                             stock_min=np.array([0.0, 0.0, 0.0]), stock_max=np.array([20.0, 20.0, 3.0]))
    tp = raster.raster_operation(inputs, BALL, {"stepover": 2.0})
    assert not tp.passes and tp.empty_reason == "the stock and the boundary leave no room for a pass"
