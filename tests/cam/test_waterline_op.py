"""cam.waterline: levels, loops on the contour, climb/conventional, ordering, links, stock to
leave, depth limits, boundary, the operations registry.

Judged with drop-cutter (the cutter touches at a loop point; material lies on the side the
direction says; a linked move never cuts into the model) and with exact geometry (a box with
stock to leave).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import intaglio_native as ig
from intaglio.cam import operations, waterline
from intaglio.cam.cutters import engine_cutter
from intaglio.cam.operations import OperationInputs
from intaglio.cam.tools import Tool

BALL = Tool(name="ball", kind="BALL", diameter=6.0)
FLAT = Tool(name="flat", kind="FLAT", diameter=6.0)
PARAMS = {"stepdown": 1.0, "sampling": 0.5, "tolerance": 0.01, "stock_to_leave": 0.0, "limit_depth": False,
          "min_z": -10.0, "max_z": 0.0,
          # the strategy's own geometry, in one layer (tests/cam/test_layers.py covers the layers)
          "max_depth_of_cut": 1000.0}


def grid_mesh(Z, spacing=1.0):
    ny, nx = Z.shape
    X, Y = np.meshgrid(spacing * np.arange(nx), spacing * np.arange(ny))
    V = np.c_[X.ravel(), Y.ravel(), Z.ravel()].astype(np.float64)
    a = (np.arange(ny - 1)[:, None] * nx + np.arange(nx - 1)[None, :]).ravel()
    T = np.concatenate([np.c_[a, a + 1, a + nx + 1], np.c_[a, a + nx + 1, a + nx]])
    return V, T.astype(np.int64)


def hills():
    g = np.arange(41, dtype=float)
    X, Y = np.meshgrid(g, g)
    Z = 6 * np.exp(-((X - 12) ** 2 + (Y - 20) ** 2) / 30) + 4 * np.exp(-((X - 29) ** 2 + (Y - 20) ** 2) / 20)
    Z[0, :] = Z[-1, :] = Z[:, 0] = Z[:, -1] = 0.0
    return grid_mesh(Z)


def crater():
    g = np.arange(41, dtype=float)
    X, Y = np.meshgrid(g, g)
    R = np.hypot(X - 20, Y - 20)
    return grid_mesh(5 * np.exp(-((R - 10) ** 2) / 6))


def box_mesh(lo, hi):
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    V = np.array([[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
                  [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]], float)
    T = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                  [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]])
    return V, T


def run(V, T, tool=BALL, **extra):
    params = dict(PARAMS, **extra)
    [toolpath] = operations.compute("WATERLINE", OperationInputs(vertices=V, triangles=T), tool, params)
    return toolpath


def test_registered_and_available():
    assert "WATERLINE" in operations.available_kinds()
    assert operations.unavailable_reason("WATERLINE") is None


def test_levels_loops_on_contour_and_order():
    V, T = hills()
    tp = run(V, T)
    assert tp.kind == "WATERLINE" and tp.passes
    zs = [float(p.points[0, 2]) for p in tp.passes]
    assert all(np.all(p.points[:, 2] == p.points[0, 2]) for p in tp.passes)
    assert zs == sorted(zs, reverse=True), "levels top to bottom"
    expected = waterline.level_heights(float(V[:, 2].max()), float(V[:, 2].min()), 1.0)
    assert set(np.round(zs, 9)) <= set(np.round(expected, 9))
    assert len(set(zs)) >= 5
    assert np.diff(sorted(set(zs))).max() <= 1.0 + 1e-9
    s = ig.Surface(V, T)
    c = engine_cutter(BALL)
    for p in tp.passes:
        assert np.array_equal(p.points[0], p.points[-1]), "a loop ends where it starts"
        h = ig.drop_cutter(s, c, p.points[:-1, :2])
        assert np.abs(h - p.points[0, 2]).max() < 1e-6
    assert tp.safe_z > V[:, 2].max()


def material_side(surface, cutter, pts, step=1e-3):
    """+1 where the model (drop height above z) is to the right of the travel, -1 to the left,
    tested a small step either side of each loop point (where the cutter touches at z)."""
    P = pts[:-1, :2]
    tangent = np.roll(P, -1, axis=0) - np.roll(P, 1, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1)[:, None]
    right = np.c_[tangent[:, 1], -tangent[:, 0]]
    z = pts[0, 2]
    h_right = ig.drop_cutter(surface, cutter, P + step * right)
    h_left = ig.drop_cutter(surface, cutter, P - step * right)
    return np.sign(h_right - z) - np.sign(h_left - z)


@pytest.mark.parametrize("direction", ["CLIMB", "CONVENTIONAL"])
def test_direction(direction):
    V, T = crater()  # outer loops around the ridge and inner loops round the hole in it
    tp = run(V, T, direction=direction)
    s = ig.Surface(V, T)
    c = engine_cutter(BALL)
    want = 1 if direction == "CLIMB" else -1  # climb with an M3 spindle: material on the right
    for p in tp.passes:
        side = material_side(s, c, p.points)
        assert np.all(side == 2 * want)


def test_outer_before_inner_and_links_are_clear():
    V, T = crater()
    tp = run(V, T, stepdown=1.5)
    s = ig.Surface(V, T)
    c = engine_cutter(BALL)
    by_level = {}
    for k, p in enumerate(tp.passes):
        by_level.setdefault(float(p.points[0, 2]), []).append(k)
    two = [ks for ks in by_level.values() if len(ks) == 2]
    assert two, "levels with an outer and an inner loop"
    for a, b in two:
        ra = np.hypot(tp.passes[a].points[:, 0] - 20, tp.passes[a].points[:, 1] - 20).mean()
        rb = np.hypot(tp.passes[b].points[:, 0] - 20, tp.passes[b].points[:, 1] - 20).mean()
        assert ra > rb, "the outer loop comes first"
        assert not tp.passes[b].linked, "from outside the ridge to inside it the tool must retract"
    check_links(s, c, tp)
    V, T = hills()
    tp = run(V, T)
    assert any(p.linked for p in tp.passes), "level-to-level moves on the open flank are linked"
    check_links(ig.Surface(V, T), c, tp)


def check_links(s, c, tp):
    for prev, p in zip(tp.passes[:-1], tp.passes[1:]):
        if not p.linked:
            continue
        a, b = prev.points[-1], p.points[0]
        t = np.linspace(0, 1, max(3, int(np.linalg.norm(b - a) / 0.02)))
        pts = a + (b - a) * t[:, None]
        h = ig.drop_cutter(s, c, pts[:, :2])
        assert np.all(pts[:, 2] >= h - 1e-6), "a linked move cuts into the model"


def test_stock_to_leave_on_a_box():
    """Flat tool, 0.5 mm to leave: the loops keep the tool 3 + 0.5 mm from the box walls."""
    V, T = box_mesh((0, 0, 0), (10, 6, 5))
    tp = run(V, T, tool=FLAT, stock_to_leave=0.5, levels=[1.0, 2.5, 4.0])
    assert len(tp.passes) == 3
    for p in tp.passes:
        P = p.points[:, :2]
        dx = np.maximum(np.maximum(-P[:, 0], P[:, 0] - 10), 0)
        dy = np.maximum(np.maximum(-P[:, 1], P[:, 1] - 6), 0)
        assert np.abs(np.hypot(dx, dy) - 3.5).max() < 1e-6
    # just above the top face the tool keeps 0.5 from the top edges: the grown tool's corner
    # (radius 0.5, its tip 0.5 below the tool's) rests 0.3 below its top there
    tp = run(V, T, tool=FLAT, stock_to_leave=0.5, levels=[5.2])
    P = tp.passes[0].points[:, :2]
    dx = np.maximum(np.maximum(-P[:, 0], P[:, 0] - 10), 0)
    dy = np.maximum(np.maximum(-P[:, 1], P[:, 1] - 6), 0)
    assert np.abs(np.hypot(dx, dy) - (3.0 + math.sqrt(0.3 * 0.7))).max() < 1e-6
    assert run(V, T, tool=FLAT, stock_to_leave=0.5, levels=[5.5]).passes == []


def test_limit_depth_and_explicit_levels():
    V, T = hills()
    tp = run(V, T, limit_depth=True, min_z=2.0, max_z=4.5, stepdown=0.5)
    zs = sorted({float(p.points[0, 2]) for p in tp.passes})
    assert zs[0] == pytest.approx(2.0, abs=1e-5) and zs[-1] <= 4.5 and len(zs) == 5
    tp = run(V, T, levels=[1.25, 3.5])
    assert sorted({float(p.points[0, 2]) for p in tp.passes}) == [1.25, 3.5]
    # a stock box clips the range: its top below the model's
    inputs = OperationInputs(vertices=V, triangles=T, stock_min=np.array([-5, -5, 0.0]),
                             stock_max=np.array([45, 45, 3.0]))
    [tp] = operations.compute("WATERLINE", inputs, BALL, PARAMS)
    assert max(float(p.points[0, 2]) for p in tp.passes) < 3.0


def test_boundary_clips_loops():
    V, T = hills()
    boundary = np.array([[-5.0, -5.0], [20.0, -5.0], [20.0, 45.0], [-5.0, 45.0]])
    inputs = OperationInputs(vertices=V, triangles=T, boundary=[boundary])
    [tp] = operations.compute("WATERLINE", inputs, BALL, PARAMS)
    assert tp.passes
    pts = np.concatenate([p.points for p in tp.passes])
    assert pts[:, 0].max() <= 20.0 + 1e-9
    full = run(V, T)
    assert any(p.points[:, 0].max() > 25 for p in full.passes)  # the second hill is cut away
    open_passes = [p for p in tp.passes if not np.array_equal(p.points[0], p.points[-1])]
    assert open_passes and all(abs(p.points[[0, -1], 0] - 20.0).max() < 1e-9 for p in open_passes)


def test_no_passes_says_why():
    V, T = hills()
    far = np.array([[100.0, 100.0], [120.0, 100.0], [120.0, 120.0], [100.0, 120.0]])
    [tp] = operations.compute("WATERLINE", OperationInputs(vertices=V, triangles=T, boundary=[far]), BALL, PARAMS)
    assert not tp.passes and "boundary leaves out all" in tp.empty_reason
    # the levels (limited depth) are above the hills' tops
    tp = run(V, T, limit_depth=True, min_z=7.0, max_z=9.0)
    assert not tp.passes and "meets the model at none of the" in tp.empty_reason and "'ball'" in tp.empty_reason


def test_bad_input_and_cancel():
    V, T = hills()
    with pytest.raises(ValueError, match="direction"):
        run(V, T, direction="SIDEWAYS")
    with pytest.raises(ValueError, match="stepdown"):
        run(V, T, stepdown=0.0)
    with pytest.raises(ValueError, match="min_z"):
        run(V, T, limit_depth=True, min_z=5.0, max_z=1.0)
    token = ig.CancelToken()
    token.cancel()
    with pytest.raises(ig.Cancelled):
        operations.compute("WATERLINE", OperationInputs(vertices=V, triangles=T), BALL, PARAMS, cancel=token)
    seen = []
    [run_progress] = operations.compute("WATERLINE", OperationInputs(vertices=V, triangles=T), BALL,
                                      dict(PARAMS, sampling=0.2), progress=lambda f: seen.append(f) or True)
    assert run_progress.passes and all(0.0 <= f <= 1.0 for f in seen)


@pytest.mark.parametrize("kind", ["WATERLINE", "RASTER"])
def test_a_stock_2_mm_larger_than_a_box_is_machined_all_round(kind):
    # Issue 14: a 30 mm box in a stock 2 mm larger all round, a 6 mm flat end mill. The tool cuts
    # up to its radius beyond its centre, so the loops (3 mm outside the box, centres outside the
    # stock) and the raster's passes off the model (cut flat at the floor) must still be made.
    # Judged by the independent G-code replay: the 2 mm ring round the box is cut to the floor.
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fixtures"))
    import gcode_replay as gr

    from intaglio.cam.gcode import JobSettings, build_program

    V, T = box_mesh((0.0, 0.0, 0.0), (30.0, 30.0, 10.0))
    lo, hi = np.array([-2.0, -2.0, 0.0]), np.array([32.0, 32.0, 10.0])
    inputs = OperationInputs(vertices=V, triangles=T.astype(np.int32), stock_min=lo, stock_max=hi)
    params = dict(PARAMS, stepdown=2.0, stepover=2.0, sampling=0.5, off_model="FLOOR")
    [tp] = operations.compute(kind, inputs, FLAT, params)
    assert tp.passes, tp.empty_reason
    text, _ = build_program([tp], JobSettings(clearance_z=15.0))
    report = gr.check_program(text, {FLAT.number: FLAT}, lo, hi, cell=0.25, default_stepdown=1000.0)
    X, Y = report.heightmap.centers()
    ring = (X < 0) | (X > 30) | (Y < 0) | (Y > 30)
    if kind == "RASTER":
        # what a raster cannot reach (a waterline's job): up to a stepover beside the walls along
        # its passes (X), and the cusps of the tool's round edge between passes at the walls across
        # them, r - sqrt(r^2 - (stepover / 2)^2) deep
        cusp = FLAT.radius - math.sqrt(FLAT.radius**2 - 1.0**2)
        ring &= ~(((Y > -2.0) & (Y < 0)) | ((Y > 30) & (Y < 32.0))) | (X < 0) | (X > 30)
        ring &= ~(((X > -cusp) & (X < 0)) | ((X > 30) & (X < 30 + cusp)))
    top = report.heightmap.top
    assert ring.sum() > 1000
    standing = ring & (top > 0.01)
    assert not standing.any(), (f"{standing.sum()} cells of the ring left standing, e.g. at "
                                f"{np.column_stack([X[standing], Y[standing]])[:4].round(2).tolist()}")
    on_box = (X > 0) & (X < 30) & (Y > 0) & (Y < 30)
    assert top[on_box].min() >= 10.0 - 1e-6  # and the box itself untouched
