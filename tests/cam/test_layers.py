"""Depth-safe finishing (cam.layers), rest finishing (cam.rest) and pencil passes (cam.pencil), checked by an
independent replay: a numpy height map of the stock (columns every 0.25 mm) that each
move of each pass lowers to the exact lowest height the cutter reaches over it
(tests/fixtures/gcode_replay.py, no engine code). For every move the replay measures
how much of the material left by the earlier moves it removes at any column (its depth
of cut); it must not exceed the operation's max depth of cut + its tolerance (plus
0.02 mm for the two grids' sampling). No gouge: no cut point below the engine's
drop-cutter height of the model.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import intaglio_native as ig
from intaglio.cam import operations
from intaglio.cam.operations import OperationInputs
from intaglio.cam.layers import layer_resolution
from intaglio.cam.pencil import pencil_finish
from intaglio.cam.raster import raster_finish
from intaglio.cam.toolpath import Pass, Toolpath
from intaglio.cam.tools import Tool

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fixtures"))
import gcode_replay  # noqa: E402

BALL3 = Tool(name="Ball 3", kind="BALL", diameter=3.0, corner_radius=1.5, flute_length=20.0)
BALL1 = Tool(name="Ball 1", kind="BALL", diameter=1.0, corner_radius=0.5, flute_length=20.0)
FLAT6 = Tool(name="Flat 6", kind="FLAT", diameter=6.0, flute_length=30.0)
LO, HI = np.array([0.0, 0.0, -10.0]), np.array([30.0, 24.0, 0.0])
GRID = 0.25
SLACK = 0.02  # the replay's and the engine's columns are on different grids


def relief():
    """A basin with a dome in it and a groove: lowest -8 mm, top at -1 (a height field, mm)."""
    x, y = np.arange(0, 30.01, 0.5), np.arange(0, 24.01, 0.5)
    X, Y = np.meshgrid(x, y)
    Z = -1.0 - 7.0 * np.exp(-(((X - 15) / 8) ** 2 + ((Y - 12) / 6) ** 2))
    Z += 5.0 * np.exp(-(((X - 15) / 2.5) ** 2 + ((Y - 12) / 2.5) ** 2))
    Z -= 1.5 * np.exp(-((X - 8) / 0.8) ** 2) * (np.abs(Y - 12) < 8)
    ny, nx = Z.shape
    V = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    idx = np.arange(nx * ny).reshape(ny, nx)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    T = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])]).astype(np.int32)
    # a skirt down to the stock bottom round the border, so the model is a solid (a waterline
    # round an open mesh's border edge grazes it: not what these tests are about)
    ring = np.concatenate([idx[0, :], idx[1:, -1], idx[-1, -2::-1], idx[-2:0:-1, 0]])
    low = len(V) + np.arange(len(ring))
    V = np.vstack([V, np.column_stack([V[ring, :2], np.full(len(ring), -10.0)])])
    nxt = np.roll(np.arange(len(ring)), -1)
    skirt = np.concatenate([np.column_stack([ring, low, low[nxt]]), np.column_stack([ring, low[nxt], ring[nxt]])])
    return V, np.concatenate([T, skirt]).astype(np.int32)


class Replay:
    """The stock as a height map of columns (tests/fixtures/gcode_replay.py, exact at each
    column), cut toolpath by toolpath; cut() gives the deepest any move cuts into what the
    moves before it left."""

    def __init__(self, lo=LO, hi=HI, step=GRID):
        self.map = gcode_replay.Heightmap.of_stock(lo, hi, step)
        self.X, self.Y = self.map.centers()

    @property
    def H(self) -> np.ndarray:
        return self.map.top

    def cut(self, toolpath):
        """Replay a toolpath (a linked pass from where the one before ended); its deepest move (mm)."""
        depth, _ = self.moves(toolpath)
        return float(depth.max()) if len(depth) else 0.0

    def moves(self, toolpath):
        """Replay a toolpath; each move's depth of cut (mm) and descent (degrees below horizontal)."""
        paths, here = [], None
        for p in toolpath.passes:
            paths.append(np.vstack([here[None, :], p.points]) if (p.linked and here is not None) else p.points)
            here = p.points[-1]
        depth = gcode_replay.replay_paths(self.map, toolpath.tool, paths)
        d = np.concatenate([np.diff(q, axis=0) for q in paths]) if paths else np.zeros((0, 3))
        return depth, np.degrees(np.arctan2(-d[:, 2], np.hypot(d[:, 0], d[:, 1])))

    def drop(self, tool, xy):
        """Brute-force drop of the tool onto the replay's columns."""
        shape, R = gcode_replay.as_shape(tool), tool.radius
        out = np.empty(len(xy))
        for n, (qx, qy) in enumerate(xy):
            m = (np.abs(self.X - qx) <= R) & (np.abs(self.Y - qy) <= R)
            d = np.hypot(self.X[m] - qx, self.Y[m] - qy)
            ok = d <= R
            out[n] = (self.H[m][ok] - shape.height(d[ok])).max() if ok.any() else -np.inf
        return out


def assert_entries_in_air(tp, replay):
    """Cut tp pass by pass into the replay: every pass not linked to the one before knows the
    material's top over its start (Pass.entry_top, where the post's ramp begins) at least as
    high as it really is then, so its entry from there down never plunges into material."""
    here = None
    for k, p in enumerate(tp.passes):
        if p.linked and here is not None:
            pts = np.vstack([here[None, :], p.points])
        else:
            assert p.entry_top is not None, f"pass {k} has no entry top"
            real = float(replay.drop(tp.tool, p.points[:1, :2])[0])
            assert real <= p.entry_top + SLACK, f"pass {k}: material up to {real:.3f}, entry top {p.entry_top:.3f}"
            pts = p.points
        gcode_replay.replay_paths(replay.map, tp.tool, [pts])
        here = p.points[-1]


def inputs(previous=()):
    V, T = relief()
    return OperationInputs(vertices=V, triangles=T, stock_min=LO, stock_max=HI, previous_toolpaths=list(previous))


RASTER = {"stepover": 1.0, "sampling": 0.5, "tolerance": 0.01}


def assert_no_gouge(tp, where):
    """No point below the drop height of the tool shrunk by the tolerance (0.01 mm): a waterline
    runs at contact distance from the skirt's vertical walls, within its chord tolerance, and
    there the full tool's drop height jumps to the wall's top."""
    V, T = relief()
    pts = np.concatenate([p.points for p in tp.passes])
    shrunk = ig.BallCutter(tp.tool.diameter - 0.02, tp.tool.flute_length)
    h = ig.drop_cutter(ig.Surface(V, T), shrunk, pts[:, :2]) - 0.01
    assert np.all(pts[:, 2] >= h - 1e-6), f"{where} gouges the model by {float((h - pts[:, 2]).max()):.3g} mm"


def roughing_like():
    """A flat 6 mm clearing levels 2 mm apart over the whole stock, 0.5 mm above the model."""
    V, T = relief()
    s, c = ig.Surface(V, T), ig.FlatCutter(6.0, 30.0)
    passes = []
    for level in (-2.0, -4.0, -6.0, -8.0):
        for k, y in enumerate(np.arange(0.0, 24.01, 3.0)):
            x = np.arange(0.0, 30.01, 0.5)
            xy = np.column_stack([x, np.full_like(x, y)])
            z = np.maximum(level, ig.drop_cutter(s, c, xy, floor=-10.0) + 0.5)
            pts = np.column_stack([xy, z])
            passes.append(Pass(points=pts if k % 2 == 0 else pts[::-1]))
    return Toolpath(name="rough", tool=FLAT6, passes=passes, kind="RASTER")


def assert_ends_where(layered, one):
    """The layered toolpath's replay leaves the stock the single-layer finish `one` leaves (0.02 mm)."""
    a, b = Replay(), Replay()
    a.cut(layered)
    b.cut(one)
    assert np.abs(a.H - b.H).max() <= 0.02


@pytest.mark.parametrize("max_depth", [None, 1.5])
def test_raster_layers_from_the_stock_box(max_depth):
    params = dict(RASTER, max_depth_of_cut=max_depth)
    [tp] = operations.compute("RASTER", inputs(), BALL3, params)
    limit = BALL3.diameter if max_depth is None else max_depth
    assert Replay().cut(tp) <= limit + 0.01 + SLACK
    assert_no_gouge(tp, "raster")
    # the last layers finish it: the replay ends where a single-layer finish (no depth limit) ends
    [one] = operations.compute("RASTER", inputs(), BALL3, dict(RASTER, max_depth_of_cut=100.0))
    assert_ends_where(tp, one)
    # it did need layers (the basin, 8 mm deep): longer than the finish itself
    V, T = relief()
    finish = raster_finish((V, T), BALL3, stepover=1.0, sampling=0.5, tolerance=0.01, stock=(0.0, 0.0, 30.0, 24.0))
    assert tp.cutting_length() > 1.1 * finish.cutting_length()
    [again] = operations.compute("RASTER", inputs(), BALL3, params)
    assert all(np.array_equal(p.points, q.points) for p, q in zip(tp.passes, again.passes))


def test_a_big_ball_at_a_small_depth_of_cut_layers_on_the_spacing_floor():
    # A 6 mm ball at 1 mm would want columns 0.03 mm apart for the spread drop's allowance at
    # its vertical rim (cam.layers.layer_resolution); it layers on 0.1 mm columns: each layer
    # at most 1 mm into what the layers above left, and the last where one layer ends.
    ball6 = Tool(name="Ball 6", kind="BALL", diameter=6.0, corner_radius=3.0, flute_length=20.0)
    assert layer_resolution(ball6, 1.0) == pytest.approx(0.1)
    params = dict(RASTER, stepover=1.5, max_depth_of_cut=1.0)
    [tp] = operations.compute("RASTER", inputs(), ball6, params)
    assert Replay().cut(tp) <= 1.0 + 0.01 + SLACK
    assert_no_gouge(tp, "raster")
    [one] = operations.compute("RASTER", inputs(), ball6, dict(params, max_depth_of_cut=100.0))
    assert_ends_where(tp, one)


def test_raster_after_a_roughing_is_one_layer_where_little_is_left():
    rough = roughing_like()
    replay = Replay()
    replay.cut(rough)
    entries = Replay()
    entries.cut(rough)
    [tp] = operations.compute("RASTER", inputs([rough]), BALL3, dict(RASTER, max_depth_of_cut=1.5))
    assert replay.cut(tp) <= 1.5 + 0.01 + SLACK
    assert_no_gouge(tp, "raster")
    assert_entries_in_air(tp, entries)
    [one] = operations.compute("RASTER", inputs([rough]), BALL3, dict(RASTER, max_depth_of_cut=100.0))
    # layers only where the roughing left more than 1.5 mm (its 2 mm terraces' corners)
    assert tp.cutting_length() <= 1.35 * one.cutting_length()


def test_no_plunge_inside_a_pass():
    """After the roughing (which cannot enter the groove) the finishes follow the groove's walls
    down: no move goes down at 45 degrees or steeper more than 0.5 mm into the material (the
    demo's replay limits): it ramps down at 40 degrees or takes 0.3 mm at a time there."""
    rough = roughing_like()
    replay = Replay(step=0.1)
    replay.cut(rough)
    [raster] = operations.compute("RASTER", inputs([rough]), BALL3, dict(RASTER, stepover=0.5))
    [pencil] = operations.compute("PENCIL", inputs([rough, raster]), BALL1, {"tolerance": 0.01})
    for tp in (raster, pencil):
        depth, descent = replay.moves(tp)
        dives = (descent >= 45.0) & (depth > 0.5)
        assert not dives.any(), f"{tp.kind}: {int(dives.sum())} moves plunge, deepest {depth[dives].max():.2f} mm"
        if tp is raster:  # it does go down the walls into material: ramps at 40 degrees
            assert ((descent >= 35.0) & (depth > 0.5)).sum() >= 3


# (An earlier replay here measured each pass's removal as a whole on columns that included
# the stock's edge, and read 2.31 mm for a steep-and-shallow loop whose ball only touched the
# stock's side face there; move by move, at column centres, it cuts at most 1.71 mm at
# 0.25 mm columns and 1.77 mm at 0.05 mm.)
@pytest.mark.parametrize("kind", ["WATERLINE", "STEEP_SHALLOW"])
def test_waterline_and_steep_shallow_depth(kind):
    params = {"stepdown": 1.0, "stepover": 1.5, "sampling": 0.5, "tolerance": 0.01, "max_depth_of_cut": 2.0}
    for previous in ([], [roughing_like()]):
        replay = Replay()
        for tp in previous:
            replay.cut(tp)
        [tp] = operations.compute(kind, inputs(previous), BALL3, params)
        assert replay.cut(tp) <= 2.0 + 0.01 + SLACK, f"{kind} after {len(previous)} operation(s)"
        assert_no_gouge(tp, kind)


def test_rest_machines_only_what_was_left():
    [big] = operations.compute("RASTER", inputs(), BALL3, dict(RASTER, max_depth_of_cut=100.0))
    replay = Replay(step=0.1)  # fine enough for the groove a 1 mm ball reaches into
    replay.cut(big)
    threshold = 0.1
    [rest] = operations.compute("REST", inputs([big]), BALL1, dict(RASTER, stepover=0.4, sampling=0.3,
                                                                   rest_threshold=threshold))
    assert rest.kind == "REST" and rest.passes
    assert_no_gouge(rest, "rest")
    # what the small tool reaches: its single-layer raster finish over the same region
    [full] = operations.compute("RASTER", inputs(), BALL1, dict(RASTER, stepover=0.4, sampling=0.3,
                                                             max_depth_of_cut=100.0))
    pts = np.concatenate([p.points for p in full.passes])
    left = replay.drop(BALL1, pts[:, :2]) - pts[:, 2]
    above = pts[left > threshold]
    assert len(above) > 20, "the big ball must leave something in the groove"
    assert len(above) < 0.5 * len(pts)
    # rest points lie within the tool's radius (plus a sample) of where more than the threshold was
    # left (less the grids' SLACK: the engine's height map decides at its own columns)
    rp = np.concatenate([p.points for p in rest.passes])
    near_left = pts[left > threshold - SLACK]
    near = np.min(np.hypot(rp[:, None, 0] - near_left[None, :, 0], rp[:, None, 1] - near_left[None, :, 1]), axis=1)
    assert near.max() <= BALL1.radius + 0.3 + 1e-6
    assert replay.cut(rest) <= BALL1.diameter + 0.01 + SLACK
    after = replay.drop(BALL1, above[:, :2]) - above[:, 2]
    assert after.max() <= threshold + 0.01 + SLACK, "after the rest pass it is within the threshold"


@pytest.mark.parametrize("max_depth", [None, 0.5])
def test_pencil_after_a_finish_cleans_the_groove_in_layers(max_depth):
    """The 3 mm ball bridges the groove (1.5 mm deep, its bottom curved 0.2 mm): a 1 mm ball's
    pencil passes run along it, cut no deeper than their depth of cut into what the ball left,
    enter from the air and never gouge."""
    [big] = operations.compute("RASTER", inputs(), BALL3, dict(RASTER, max_depth_of_cut=100.0))
    [tp] = operations.compute("PENCIL", inputs([big]), BALL1, {"tolerance": 0.01, "max_depth_of_cut": max_depth})
    assert tp.kind == "PENCIL" and tp.passes
    replay, entries = Replay(step=0.1), Replay(step=0.1)
    replay.cut(big), entries.cut(big)
    limit = BALL1.diameter if max_depth is None else max_depth
    assert replay.cut(tp) <= limit + 0.01 + SLACK
    assert_no_gouge(tp, "pencil")
    assert_entries_in_air(tp, entries)
    # one pass runs the groove's length (|y - 12| < 8) but where the ball meets its end walls,
    # beside x = 8 (the basin's slope moves the contact to its lower side, up to 0.7 mm at the
    # walls)
    groove = [p.points for p in tp.passes if np.abs(p.points[:, 0] - 8.0).max() <= 0.75]
    assert min(float(g[:, 1].min()) for g in groove) <= 4.0 + BALL1.diameter
    assert max(float(g[:, 1].max()) for g in groove) >= 20.0 - BALL1.diameter
    # the layers go all the way: after them the tool reaches the unlayered passes' heights
    finish = pencil_finish(relief(), BALL1, stock=(LO[0], LO[1], HI[0], HI[1]))
    pts = np.concatenate([p.points for p in finish.passes])
    assert (replay.drop(BALL1, pts[:, :2]) - pts[:, 2]).max() <= 0.01 + SLACK


@pytest.mark.parametrize("kind", ["RASTER", "WATERLINE", "STEEP_SHALLOW", "REST", "PENCIL"])
def test_bad_input(kind):
    prev = [roughing_like()]
    base = {"stepdown": 1.0, "stepover": 1.5, "sampling": 0.5, "tolerance": 0.01}
    with pytest.raises(ValueError, match="max_depth_of_cut must be positive"):
        operations.compute(kind, inputs(prev), BALL3, dict(base, max_depth_of_cut=0.0))
    wide = Tool(name="Huge", kind="BALL", diameter=40.0, corner_radius=20.0, flute_length=50.0)
    with pytest.raises(ValueError, match="wider than the stock"):
        operations.compute(kind, inputs(prev), wide, base)
    thin = inputs(prev)
    thin.stock_min = np.array([0.0, 0.0, -1.0])
    with pytest.raises(ValueError, match="not more than the stock to leave"):
        operations.compute(kind, thin, BALL3, dict(base, stock_to_leave=1.5))
    if kind == "PENCIL":
        with pytest.raises(ValueError, match="pencil_angle must be positive"):
            operations.compute(kind, inputs(prev), BALL3, dict(base, pencil_angle=0.0))
    elif kind != "REST":
        key = "stepdown" if kind == "WATERLINE" else "stepover"
        with pytest.raises(ValueError, match=f"{key} must be positive"):
            operations.compute(kind, inputs(prev), BALL3, dict(base, **{key: 0.0}))
    else:
        with pytest.raises(ValueError, match="no operation above it"):
            operations.compute(kind, inputs(), BALL1, base)


def test_finish_never_goes_below_the_model_beside_its_edge():
    """A tapered ball nose hanging over a relief sheet's edge would drop 10 mm beside it (its
    steep cone touches the rim): the finish stops at the model's lowest point (and the stock's
    bottom), which only raises the tool, so the slab around the relief is not trenched."""
    x, y = np.arange(5.0, 25.01, 1.0), np.arange(4.0, 20.01, 1.0)
    X, Y = np.meshgrid(x, y)
    V = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, -2.0)])
    idx = np.arange(X.size).reshape(X.shape)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    T = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])]).astype(np.int32)
    tapered = Tool(name="Tapered", kind="TAPERED", diameter=3.175, tip_radius=0.25, taper_angle=5.0, flute_length=20.0)
    sheet = OperationInputs(vertices=V, triangles=T, stock_min=LO, stock_max=HI)
    [tp] = operations.compute("RASTER", sheet, tapered, dict(RASTER, max_depth_of_cut=3.0))
    lowest = min(float(p.points[:, 2].min()) for p in tp.passes)
    assert lowest >= -2.0 - 1e-9, lowest
    beside = np.concatenate([p.points for p in tp.passes])
    assert (beside[:, 0] > 25.5).any()  # it does reach beyond the edge (by what the cutter touches)
