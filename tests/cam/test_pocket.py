"""Pocketing lettering in Blender's font: coverage, no overcut, links inside the cleared area."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("intaglio_native")
shapely = pytest.importorskip("shapely")
from shapely.geometry import LineString, Point, Polygon  # noqa: E402
from shapely.ops import unary_union  # noqa: E402

from intaglio.cam import operations, pocket  # noqa: E402
from intaglio.cam.operations import OperationInputs  # noqa: E402
from intaglio.cam.tools import Tool  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fixtures"))
import lettering  # noqa: E402

TOL = 0.005


even_odd = lettering.even_odd


@pytest.fixture(scope="module")
def words():
    _, loops = lettering.load("words")
    return loops, even_odd(loops)


def run(loops, radius, stepover, count=-1, **extra):
    tool = Tool(name="end mill", kind="FLAT", diameter=2 * radius)
    params = dict(depth=1.0, offset_count=count, stepover=stepover, tolerance=TOL, **extra)
    inputs = OperationInputs(loops=loops, stock_min=np.array([-5.0, -5, -10]), stock_max=np.array([80.0, 20, 3]))
    [toolpath] = operations.compute("POCKET", inputs, tool, params)
    return toolpath


def cleared_area(tp, radius):
    return unary_union([LineString(p.points[:, :2]).buffer(radius, quad_segs=32) for p in tp.passes])


def uncut_pieces(poly, cleared, radius):
    reachable = poly.buffer(-radius, quad_segs=64).buffer(radius, quad_segs=64)
    unc = reachable.difference(cleared)
    return [g for g in getattr(unc, "geoms", [unc]) if not g.is_empty]


def inradius(g):
    return shapely.maximum_inscribed_circle(g, 1e-4).length if g.area > 1e-10 else 0.0


@pytest.mark.parametrize("radius,stepover", [(0.2, 0.15), (0.1, 0.06)])
def test_whole_pocket_leaves_no_island(words, radius, stepover):
    loops, poly = words
    tp = run(loops, radius, stepover)
    assert tp.kind == "POCKET"
    assert np.allclose(np.concatenate([p.points[:, 2] for p in tp.passes]), 3.0 - 1.0)
    cleared = cleared_area(tp, radius)
    # stepover <= radius: everything the tool can reach is cut (chord sag and buffer facets aside)
    worst = max((inradius(g) for g in uncut_pieces(poly, cleared, radius)), default=0.0)
    assert worst <= 2 * TOL
    # and nothing outside the letters
    assert cleared.difference(poly.buffer(TOL)).area <= 1e-4


@pytest.mark.parametrize("stepover", [0.3, 0.38])
def test_stepover_above_the_radius_is_finished_along_the_medial_axis(words, stepover):
    # Offsets spaced more than the radius apart leave material where the letters narrow
    # between two levels; the medial-axis passes clear it.
    loops, poly = words
    radius = 0.2
    tp = run(loops, radius, stepover)
    cleared = cleared_area(tp, radius)
    worst = max((inradius(g) for g in uncut_pieces(poly, cleared, radius)), default=0.0)
    assert worst <= 2 * TOL
    assert cleared.difference(poly.buffer(TOL)).area <= 1e-4
    # without them (offset loops only) islands as large as stepover - radius remain
    from intaglio.cam import outlines as ol
    region = ol.region(loops)
    ds = pocket.pocket_distances(radius, stepover, -1, region.max_clearance)
    only_loops, *_ = region.levels(ds, TOL)
    bare = unary_union([LineString(np.vstack([L, L[:1]])).buffer(radius, quad_segs=32) for L in only_loops])
    bare_worst = max((inradius(g) for g in uncut_pieces(poly, bare, radius)), default=0.0)
    assert bare_worst > 0.5 * (stepover - radius)
    assert bare_worst <= stepover - radius + 2 * TOL


def test_tool_centres_stay_a_radius_from_the_outline(words):
    loops, poly = words
    radius = 0.2
    tp = run(loops, radius, 0.15)
    boundary = poly.boundary
    for p in tp.passes:
        for q in p.points[::9]:
            assert poly.contains(Point(q[:2]))
            assert boundary.distance(Point(q[:2])) >= radius - TOL


def test_links_stay_inside_the_cleared_area(words):
    loops, poly = words
    radius = 0.2
    tp = run(loops, radius, 0.15, stepdown=0.5)
    linked = 0
    swept = []
    for prev, cur in zip(tp.passes[:-1], tp.passes[1:]):
        swept.append(LineString(prev.points[:, :2]).buffer(radius, quad_segs=32))
        if not cur.linked:
            continue
        linked += 1
        link = LineString([prev.points[-1, :2], cur.points[0, :2]]) if not np.allclose(
            prev.points[-1, :2], cur.points[0, :2]) else Point(cur.points[0, :2])
        # the tool centre moves only through material the passes before have removed
        done = unary_union(swept[-3:])
        assert done.buffer(1e-9).contains(link)
        assert prev.points[-1, 2] == cur.points[0, 2]
    assert linked >= 10


def test_branches_are_not_interleaved(words):
    # a separate pocket (a letter) is finished before the next one starts
    loops, poly = words
    tp = run(loops, 0.2, 0.15)
    pieces = list(poly.geoms)
    owner = []
    for p in tp.passes:
        q = Point(p.points[0, :2])
        owner.append(next(i for i, g in enumerate(pieces) if g.buffer(1e-6).contains(q)))
    changes = sum(1 for a, b in zip(owner[:-1], owner[1:]) if a != b)
    assert changes == len(set(owner)) - 1


def test_offset_count_meanings(words):
    loops, _ = words
    assert pocket.pocket_distances(0.2, 0.1, 1, 5.0) == [0.2]
    assert pocket.pocket_distances(0.2, 0.1, 3, 5.0) == pytest.approx([0.2, 0.3, 0.4])
    assert pocket.pocket_distances(0.2, 0.1, -1, 0.55) == pytest.approx([0.2, 0.3, 0.4, 0.5])
    with pytest.raises(ValueError, match="offset count"):
        pocket.pocket_distances(0.2, 0.1, 0, 5.0)
    one = run(loops, 0.2, 0.1, count=1)
    two = run(loops, 0.2, 0.1, count=2)
    assert len(two.passes) > len(one.passes)
    assert len(one.passes) == len(operations.compute(
        "PROFILE", OperationInputs(loops=loops), Tool(name="t", kind="FLAT", diameter=0.4),
        dict(depth=1.0, profile_side="INSIDE", tolerance=TOL))[0].passes)


def test_pocket_errors(words):
    loops, _ = words
    with pytest.raises(ValueError, match="too narrow"):
        run(loops, 3.0, 0.5)
    with pytest.raises(ValueError, match="V-carve"):
        operations.compute("POCKET", OperationInputs(loops=loops), Tool(name="v", kind="V", angle=60),
                           dict(depth=1.0, stepover=0.1))
    with pytest.raises(ValueError, match="fill rule must be one of NONZERO, EVEN_ODD"):
        operations.compute("POCKET", OperationInputs(loops=loops), Tool(name="t", kind="FLAT", diameter=0.2),
                           dict(depth=1.0, stepover=0.1, fill_rule="WINDING"))


def test_a_self_crossing_outline_is_pocketed_as_it_fills():
    # A bow tie fills two triangles meeting at their tips (either rule): both are cleared, each
    # pass inside its own triangle.
    bow = [np.array([[0, 0], [2, 2], [2, 0], [0, 2]], float)]
    passes = run(bow, 0.1, 0.05).passes
    xs = np.concatenate([p.points[:, 0] for p in passes])
    assert (xs < 0.9).any() and (xs > 1.1).any()
    for p in passes:
        x, y = p.points[:, 0], p.points[:, 1]
        left = (x < 1).all() and (np.abs(y - 1) <= 1 - x + 1e-9).all()
        right = (x > 1).all() and (np.abs(y - 1) <= x - 1 + 1e-9).all()
        assert left or right


SQUARE = [np.array([[-20.0, -20.0], [20.0, -20.0], [20.0, 20.0], [-20.0, 20.0]])]


def _distance_to_passes(points, passes):
    """Distance of each (N, 2) point to the nearest segment of the passes."""
    a = np.concatenate([p.points[:-1, :2] for p in passes if len(p.points) > 1])
    b = np.concatenate([p.points[1:, :2] for p in passes if len(p.points) > 1])
    d = b - a
    dd = np.maximum((d * d).sum(axis=1), 1e-300)
    out = np.empty(len(points))
    for i, q in enumerate(points):
        t = np.clip(((q - a) * d).sum(axis=1) / dd, 0.0, 1.0)
        out[i] = np.hypot(*(a + t[:, None] * d - q).T).min()
    return out


def test_stepover_wider_than_the_tool_is_refused_naming_the_operation_and_tool():
    # Issue 17: a 40 mm square, 3 mm flat end mill, stepover 10 mm left 1,152 of 1,225 floor
    # sample points uncut, silently.
    tool = Tool(name="3 mm flat", kind="FLAT", diameter=3.0)
    with pytest.raises(ValueError, match=r"^operation 'Clear': the pocket's stepover 10 mm is wider than tool "
                                         r"'3 mm flat' \(3 mm\).*at most 3 mm"):
        operations.compute("POCKET", OperationInputs(loops=SQUARE), tool, dict(depth=1.0, stepover=10.0),
                           name="Clear")
    floor_tool = Tool(name="floor mill", kind="FLAT", diameter=2.0)
    with pytest.raises(ValueError, match=r"V-carve: the V-carve floor's stepover 2.5 mm is wider than tool 'floor mill'"):
        operations.compute("VCARVE", OperationInputs(loops=SQUARE), Tool(name="v", kind="V", diameter=20.0),
                           dict(max_depth=1.0, stepover=2.5, floor_tool=floor_tool))


@pytest.mark.parametrize("stepover", [1.0, 2.2, 3.0])
def test_every_floor_point_is_within_the_tool_radius_of_a_pass(stepover):
    tool = Tool(name="3 mm flat", kind="FLAT", diameter=3.0)
    [tp] = operations.compute("POCKET", OperationInputs(loops=SQUARE), tool,
                            dict(depth=1.0, stepover=stepover, tolerance=TOL))
    g = np.linspace(-20.0, 20.0, 37)[1:-1]  # 35 x 35 = 1,225 sample points of the floor
    pts = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    # the floor the tool can reach: all but the corner fillets of its radius
    reach = tool.radius
    corner_gap = np.hypot(*np.maximum(np.abs(pts) - (20.0 - reach), 0.0).T)
    floor = pts[corner_gap <= reach]
    assert len(floor) > 1200
    assert _distance_to_passes(floor, tp.passes).max() <= reach + TOL
