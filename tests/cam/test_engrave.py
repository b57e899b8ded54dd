"""Engraving (cam/engrave.py) and single-line strokes (cam/strokes.py), without bpy.

The passes are judged by peers and brute force, not by our own code: shapely for the distance
between the passes and the paths, the independent drop-cutter of
tests/fixtures/dropcutter_reference.py for the projected depth, and the G-code replay of
tests/fixtures/gcode_replay.py (a heightmap of the stock) for the depth of every move below
the material left, plunges and rapids.
"""
from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import example, given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fixtures"))
import dropcutter_reference as ref  # noqa: E402
import gcode_replay as gr  # noqa: E402
import hershey_font  # noqa: E402
import lettering  # noqa: E402
from grbl_parser import gvalidate  # noqa: E402

from intaglio.cam import operations  # noqa: E402
from intaglio.cam.cutters import engine_cutter  # noqa: E402
from intaglio.cam.gcode import RAMP, JobSettings, build_program  # noqa: E402
from intaglio.cam.operations import OperationInputs  # noqa: E402
from intaglio.cam.strokes import split_retraced, unfold_retraced, unfold_tree  # noqa: E402
from intaglio.cam.tools import Tool  # noqa: E402

TOL = 0.01
VBIT = Tool(name="V 60", kind="V", number=1, diameter=6.0, angle=60.0, feed=800.0, plunge_feed=200.0)
BALL = Tool(name="ball 1", kind="BALL", number=2, diameter=1.0, feed=600.0, plunge_feed=150.0)


def wave(z=0.0, n=400):
    """An open curve 40 mm long in X, a sine wave 5 mm high, sampled finely, at height z."""
    x = np.linspace(0.0, 40.0, n)
    return np.column_stack([x, 5.0 * np.sin(x / 6.0), np.full(n, z)])


def circle(cx, cy, r, z=0.0, n=200):
    a = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a), np.full(n, z)])


def inputs(paths=(), loops=(), lo=(-10.0, -20.0, -10.0), hi=(60.0, 20.0, 0.0), **kw):
    return OperationInputs(paths=[np.asarray(p) for p in paths], loops=[np.asarray(L) for L in loops],
                           stock_min=np.array(lo), stock_max=np.array(hi), **kw)


def hausdorff_xy(toolpath, lines) -> tuple[float, float]:
    """(farthest pass point from the lines, farthest line point from the passes) in XY (shapely)."""
    cut = shapely.MultiLineString([p.points[:, :2] for p in toolpath.passes if len(p.points) >= 2])
    target = shapely.MultiLineString([np.asarray(L)[:, :2] for L in lines])
    pts = np.concatenate([p.points[:, :2] for p in toolpath.passes])
    there = float(shapely.distance(shapely.points(pts), target).max())
    dense = shapely.segmentize(target, 0.05)
    back = float(shapely.distance(shapely.points(shapely.get_coordinates(dense)), cut).max())
    return there, back


def test_open_path_is_followed_at_the_depth_in_levels():
    path = wave(z=2.0)
    [tp] = operations.compute("ENGRAVE", inputs([path], hi=(60.0, 20.0, 2.0)), VBIT,
                            dict(depth=1.5, stepdown=0.5, tolerance=TOL))
    assert tp.kind == "ENGRAVE" and len(tp.passes) == 3
    assert [p.linked for p in tp.passes] == [False, True, True]
    there, back = hausdorff_xy(tp, [path])
    assert there <= 1e-9 and back <= 1e-9  # on the line, end to end
    floors = [float(p.points[:, 2].min()) for p in tp.passes]
    assert floors == pytest.approx([1.5, 1.0, 0.5], abs=1e-12)  # below the path's own plane z = 2
    assert tp.passes[0].points[0, 2] == pytest.approx(2.0) and tp.passes[0].entry_top == pytest.approx(2.0)
    # levels alternate ends: each starts where the one before ended
    for a, b in zip(tp.passes, tp.passes[1:]):
        assert np.allclose(a.points[-1], b.points[0])


def test_a_single_level_without_stepdown_and_a_closed_loop_on_the_line():
    loop = circle(20.0, 0.0, 8.0)
    [tp] = operations.compute("ENGRAVE", inputs(loops=[loop]), BALL, dict(depth=0.4, tolerance=TOL))
    assert len(tp.passes) == 1
    p = tp.passes[0].points
    there, back = hausdorff_xy(tp, [np.vstack([loop, loop[:1]])])
    assert there <= 1e-9 and back <= 1e-9  # on the (sampled) circle, all round
    assert p[:, 2].min() == pytest.approx(-0.4) and p[0, 2] == pytest.approx(0.0)
    # the ramp's stretch is cut again at the full depth at the end
    assert np.allclose(p[-1, :2], p[np.flatnonzero(p[:, 2] == p[:, 2].min())[0], :2])


def _replay(tp, stepdown, entry=RAMP, cell=0.1):
    # the toolpath as it is: merged lines (or fitted arcs) a level cut the other way round may lie
    # up to twice their tolerance beside the level before, and the replay counts the sliver of
    # groove wall that shaves as a cut as deep as the wall
    settings_ = JobSettings(post="linuxcnc", entry=entry, use_arcs=False, merge_lines=False, clearance_z=10.0)
    text, _ = build_program([tp], settings_)
    lo, hi = np.array([-5.0, -12.0, -6.0]), np.array([45.0, 12.0, 0.0])
    return text, gr.check_program(text, {tp.tool.number: tp.tool}, lo, hi, cell=cell, stepdowns={tp.name: stepdown})


@pytest.mark.parametrize("tool", [VBIT, BALL], ids=["V-bit", "ball"])
def test_no_move_cuts_deeper_than_stepdown_and_nothing_plunges(tool, tmp_path):
    """The G-code replayed into a heightmap: no move cuts deeper than the stepdown into what the
    earlier moves left, no plunge, no rapid touches the stock; the groove is at the depth."""
    [tp] = operations.compute("ENGRAVE", inputs([wave()], loops=[circle(20.0, 0.0, 6.0)]), tool,
                            dict(depth=1.2, stepdown=0.5, tolerance=TOL))
    tp.name = "Engrave"
    text, rep = _replay(tp, 0.5)
    assert len(rep.over_stepdown()) == 0, rep.summary()
    assert len(rep.plunges(0.05)) == 0, rep.summary()
    assert len(rep.rapid_touches()) == 0 and len(rep.below_stock()) == 0
    assert float(rep.heightmap.top.min()) == pytest.approx(-1.2, abs=1e-3)
    gvalidate(build_program([tp], JobSettings(post="grbl", entry=RAMP))[0], tmp_path)  # grbl's own parser


def test_engraving_below_a_raised_curve_and_order():
    a, b = wave(z=5.0), wave(z=5.0)[::-1] + [0.0, 8.0, 0.0]
    [tp] = operations.compute("ENGRAVE", inputs([a, b], hi=(60.0, 20.0, 5.0)), VBIT, dict(depth=0.3))
    assert len(tp.passes) == 2 and tp.passes[1].linked is False
    assert min(p.points[:, 2].min() for p in tp.passes) == pytest.approx(4.7)
    # the second path starts at the end nearer the first one's end (cam.ordering reverses it)
    assert np.hypot(*(tp.passes[0].points[-1, :2] - tp.passes[1].points[0, :2])) <= 8.0 + 1e-9


def test_projection_stays_at_the_depth_below_the_relief():
    """The projected groove's tip is `depth` below the tool dropped on the relief, compared with
    an independent brute-force drop-cutter along the whole pass (between the samples too)."""
    V, T = ref.relief(41, size=40.0, amplitude=0.6)
    V[:, 1] -= 20.0
    path = wave(z=0.0, n=60)
    depth = 0.4
    [tp] = operations.compute("ENGRAVE", inputs([path], vertices=V, triangles=T.astype(np.int32), hi=(60.0, 20.0, 3.0)),
                            BALL, dict(depth=depth, stepdown=0.25, tolerance=TOL))
    assert len(tp.passes) == 2
    last = tp.passes[-1].points
    cutter = engine_cutter(BALL)
    z_ref = ref.exact_drop_height(cutter, V, T, last[:, :2])
    # the level ramps from 0.25 to 0.4 below the relief over its first stretch, then stays at 0.4
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(last[:, :2], axis=0).T))])
    ramp = 0.25 / math.tan(math.radians(30.0))
    expected = np.where(s < ramp, 0.25 + 0.15 * np.minimum(s / ramp, 1.0), depth)
    assert np.abs((z_ref - last[:, 2]) - expected).max() <= 1e-6
    # between the samples: the straight moves stay within the tolerance of depth below the relief
    seg = np.linspace(0.0, 1.0, 9)[1:-1]
    w = seg[None, :, None]
    mid = (last[:-1, None, :] * (1 - w) + last[1:, None, :] * w).reshape(-1, 3)[::7]  # the brute force is slow
    want = (expected[:-1, None] * (1 - seg[None, :]) + expected[1:, None] * seg[None, :]).ravel()[::7]
    z_mid = ref.exact_drop_height(cutter, V, T, mid[:, :2])
    assert np.abs((z_mid - mid[:, 2]) - want).max() <= TOL + 1e-6
    first = tp.passes[0].points
    assert first[0, 2] == pytest.approx(ref.exact_drop_height(cutter, V, T, first[:1, :2])[0], abs=1e-6)


def test_projection_off_the_relief_cuts_short_or_says_why():
    V, T = ref.relief(11, size=10.0, amplitude=0.3)
    half_over = wave(z=0.0)  # x 0 .. 40, the relief covers 0 .. 10
    [tp] = operations.compute("ENGRAVE", inputs([half_over], vertices=V, triangles=T.astype(np.int32)), BALL,
                            dict(depth=0.2))
    assert tp.passes and max(p.points[:, 0].max() for p in tp.passes) <= 10.0 + BALL.radius + 1e-6
    away = wave(z=0.0) + [100.0, 0.0, 0.0]
    [tp] = operations.compute("ENGRAVE", inputs([away], vertices=V, triangles=T.astype(np.int32), hi=(150, 20, 0)),
                            BALL, dict(depth=0.2))
    assert not tp.passes and "no path passes over the projection surface" in tp.empty_reason


def test_bad_settings_and_empty_inputs_are_refused():
    with pytest.raises(ValueError, match="operation 'E': parameter 'depth' must be positive"):
        operations.compute("ENGRAVE", inputs([wave()]), VBIT, dict(depth=0.0), name="E")
    with pytest.raises(ValueError, match="Engrave needs at least one curve or text object"):
        operations.compute("ENGRAVE", inputs(), VBIT, {})
    dot = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 0.0]])
    [tp] = operations.compute("ENGRAVE", inputs([dot]), VBIT, dict(depth=0.2))
    assert not tp.passes and "a dot cannot be engraved" in tp.empty_reason


# ---------------------------------------------------------------- retraced strokes
def retraced(stroke: np.ndarray, start: int = 0) -> np.ndarray:
    """The closed contour a single-line font draws for a stroke, started at vertex `start`."""
    loop = np.concatenate([stroke, stroke[-2:0:-1]])
    return np.roll(loop, -start, axis=0)


@st.composite
def strokes(draw):
    """Open polylines that do not turn straight back: 2 to 12 points, segments 0.3 to 5 mm,
    turning at most 150 degrees at a vertex."""
    n = draw(st.integers(2, 12))
    heading = draw(st.floats(-math.pi, math.pi))
    pts = [np.array([draw(st.floats(-20, 20)), draw(st.floats(-20, 20))])]
    for _ in range(n - 1):
        length = draw(st.floats(0.3, 5.0))
        pts.append(pts[-1] + length * np.array([math.cos(heading), math.sin(heading)]))
        heading += math.radians(draw(st.floats(-150.0, 150.0)))
    return np.array(pts)


def _same_stroke(got, stroke) -> bool:
    return got is not None and len(got) == len(stroke) and (np.allclose(got, stroke) or np.allclose(got[::-1], stroke))


@settings(max_examples=60, deadline=None)
@given(stroke=strokes(), start=st.integers(0, 30))
@example(stroke=np.array([[0.0, 0.0], [10.0, 0.0]]), start=1)
@example(stroke=np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 5.0]]), start=2)
def test_a_retraced_stroke_is_unfolded(stroke, start):
    loop = retraced(stroke, start % (2 * len(stroke) - 2))
    assert _same_stroke(unfold_retraced(loop, TOL), stroke)


def test_a_return_path_sampled_differently_still_unfolds():
    stroke = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 6.0]])
    back = np.array([[10.0, 3.0], [10.0, 0.0], [7.5, 0.004], [2.5, 0.0]])  # extra points, 4 um off
    loop = np.concatenate([stroke, back])
    got = unfold_retraced(loop, TOL)
    assert got is not None and np.allclose(got[[0, -1]], stroke[[0, -1]])


@settings(max_examples=40, deadline=None)
@given(n=st.integers(3, 40), radius=st.floats(0.2, 30.0), wobble=st.floats(0.0, 0.4), seed=st.integers(0, 2**16))
@example(n=3, radius=0.2, wobble=0.0, seed=0)
def test_ordinary_outlines_are_not_strokes(n, radius, wobble, seed):
    """Star-shaped polygons (any radius, jagged) enclose area: they stay loops."""
    rng = np.random.default_rng(seed)
    a = np.sort(rng.uniform(0, 2 * np.pi, n)) if n > 3 else np.array([0.0, 2.1, 4.2])
    r = radius * (1.0 + wobble * rng.uniform(-1, 1, len(a)))
    assert unfold_retraced(np.column_stack([r * np.cos(a), r * np.sin(a)]), TOL) is None


def test_thin_outlines_and_near_retraces_stay_loops():
    slot = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 0.05], [0.0, 0.05]])  # a 0.05 mm slot: has area
    assert unfold_retraced(slot, TOL) is None
    off = np.array([[0.0, 0.0], [10.0, 0.0], [5.0, 0.03]])  # back 0.03 mm off the way out
    assert unfold_retraced(off, TOL) is None
    assert unfold_retraced(np.array([[0.0, 0.0], [10.0, 0.0], [5.0, 0.03]]), 0.05) is not None


def test_retraced_loops_are_engraved_once_as_open_strokes():
    """A single-line 'T' (two retraced strokes) beside an ordinary ring: the strokes are engraved
    as open paths (each once), the ring on its line."""
    bar, stem = np.array([[0.0, 10.0], [8.0, 10.0]]), np.array([[4.0, 10.0], [4.0, 0.0]])
    ring = circle(20.0, 5.0, 4.0)[:, :2]
    [tp] = operations.compute("ENGRAVE", inputs(loops=[retraced(bar), retraced(stem, 1), ring]), VBIT,
                            dict(depth=0.3, tolerance=TOL))
    assert len(tp.passes) == 3
    there, back = hausdorff_xy(tp, [bar, stem, np.vstack([ring, ring[:1]])])
    assert there <= 1e-9 and back <= 1e-9
    lengths = sorted(float(np.hypot(*np.diff(p.points[:, :2], axis=0).T).sum()) for p in tp.passes)
    ramp = 0.3 / math.tan(math.radians(30.0))
    # each stroke once plus its ramp and the way back over it (not twice round)
    assert lengths[0] == pytest.approx(8.0 + 2 * ramp) and lengths[1] == pytest.approx(10.0 + 2 * ramp)


@pytest.mark.parametrize("font", ["futural", "scripts", "gothiceng"])
def test_every_stroke_of_a_hershey_font_unfolds(font):
    """Debian's Hershey fonts (hershey-fonts-data) as a single-line TrueType font draws them
    (each stroke out and back, tests/fixtures/hershey_font.py), 1 mm a Hershey unit: every
    stroke comes back, whatever vertex its contour starts at."""
    path = hershey_font.HERSHEY_DIR / f"{font}.jhf"
    if not path.exists():
        if os.environ.get("CI"):
            raise RuntimeError("the Hershey fonts are missing: make debian-packages installs hershey-fonts-data")
        pytest.skip("hershey-fonts-data not installed")
    strokes, _ = hershey_font.read_jhf(path)
    all_strokes = [s / hershey_font.SCALE for glyph in strokes.values() for s in glyph]
    unfolded = [unfold_retraced(retraced(s, i % (2 * len(s) - 2)), TOL) for i, s in enumerate(all_strokes)]
    assert sum(_same_stroke(u, s) for u, s in zip(unfolded, all_strokes)) == len(all_strokes) > 150


@settings(max_examples=12, deadline=None)
@given(stroke=strokes(), scale=st.sampled_from([0.05, 0.3]), closed=st.booleans(),
       depth=st.floats(0.2, 1.5), steps=st.integers(1, 4), ball=st.booleans())
@example(stroke=np.array([[0.0, 0.0], [0.2, 0.0]]), scale=1.0, closed=False, depth=1.0, steps=2, ball=False)
@example(stroke=circle(0.0, 0.0, 0.1, n=12)[:, :2], scale=1.0, closed=True, depth=0.9, steps=3, ball=True)
def test_random_paths_never_cut_deeper_than_stepdown(stroke, scale, closed, depth, steps, ball):
    """Any path, long or shorter than a ramp, open or closed: the G-code replayed into a
    heightmap shows no move deeper than the stepdown into what the moves before left, no
    plunge, no rapid into the stock."""
    xy = (stroke - stroke.mean(axis=0)) * scale
    if closed and len(xy) < 3:
        xy = np.vstack([xy, xy[0] + [0.0, 0.2]])
    tool = BALL if ball else VBIT
    stepdown = depth / steps + 1e-3
    given_in = inputs(loops=[xy]) if closed else inputs([xy])
    [tp] = operations.compute("ENGRAVE", given_in, tool, dict(depth=depth, stepdown=stepdown, tolerance=TOL))
    tp.name = "Engrave"
    assert len(tp.passes) == steps
    text, _ = build_program([tp], JobSettings(post="linuxcnc", entry=RAMP, use_arcs=False, merge_lines=False,
                                              clearance_z=10.0))
    lo = np.append(xy.min(axis=0) - tool.radius - 1.0, -5.0)
    hi = np.append(xy.max(axis=0) + tool.radius + 1.0, 0.0)
    rep = gr.check_program(text, {tool.number: tool}, lo, hi, cell=0.1, stepdowns={"Engrave": stepdown})
    assert len(rep.over_stepdown()) == 0, rep.summary()
    assert len(rep.plunges(0.05)) == 0, rep.summary()
    assert len(rep.rapid_touches()) == 0
    assert min(float(p.points[:, 2].min()) for p in tp.passes) == pytest.approx(-depth)


# A "T" drawn as one contour round its three strokes: left end, junction, right end, junction,
# down the stem (two segments) and back up, junction (closing to the left end).
T_WALK = np.array([(0, 10), (4, 10), (8, 10), (4, 10), (4, 5), (4, 0), (4, 5), (4, 10)], dtype=np.float64)
T_STROKES = [np.array([(0, 10), (4, 10)], float), np.array([(4, 10), (8, 10)], float),
             np.array([(4, 10), (4, 5), (4, 0)], float)]


@pytest.mark.parametrize("start", range(len(T_WALK)))
def test_a_tree_walked_round_is_unfolded_into_its_strokes(start):
    got = unfold_tree(np.roll(T_WALK, -start, axis=0), TOL)
    assert got is not None and len(got) == 3
    for want in T_STROKES:  # each stroke once, either way round
        assert sum(_same_stroke(g, want) for g in got) == 1, (start, got)
    assert sorted(round(float(np.hypot(*np.diff(g, axis=0).T).sum()), 9) for g in got) == [4.0, 4.0, 10.0]
    strokes, loops = split_retraced([np.roll(T_WALK, -start, axis=0)], TOL)
    assert len(strokes) == 3 and not loops


def test_a_tree_walk_that_strays_stays_a_loop():
    strays = T_WALK.copy()
    strays[6] = (4.05, 5.0)  # the way back up the stem passes 0.05 mm beside the way down
    assert unfold_tree(strays, TOL) is None and unfold_retraced(strays, TOL) is None


@pytest.mark.parametrize("text", ["words", "bench"])
def test_ordinary_lettering_has_no_strokes(text):
    """Blender's own font (the lettering fixture): no outline is taken for a stroke."""
    _, loops = lettering.load(text)
    strokes, kept = split_retraced(loops, TOL)
    assert not strokes and len(kept) == len(loops) > 20
