"""Climb and conventional milling (issue 14), judged from the exported G-code and the part.

The programs are written by cam.gcode (arcs fitted) and read back by the independent replay
(tests/fixtures/gcode_replay.py); the oracle uses none of cam's orientation helpers. For each
horizontal feed move that runs along a wall (the tool's edge on the wall: its axis one radius
from the wall's outline, arcs sampled into short chords), it looks a little beyond the tool's
edge to the right and to the left of the moving tool and asks shapely which of the two points
lies in the material: the part for an outside profile or a waterline, the stock around a hole
or a pocket, an island in a pocket. Climb milling with an M3 spindle keeps it on the right,
which is the same as: seen from +Z, outside loops clockwise, holes and pockets counter-
clockwise; conventional milling the reverse.

Cases: a 40 mm square and the lettering fixture "Boa & 8 Rodeo" (scaled 5x: 35 mm letters with
counters), for OUTSIDE and INSIDE profiles, pockets (the square with an island), waterlines
around the extruded shapes, 3D roughing around a box, the V-carve floor and one-way rasters.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, box
from shapely.ops import nearest_points

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fixtures"))
import gcode_replay as gr  # noqa: E402
import lettering  # noqa: E402

from intaglio.cam import operations  # noqa: E402
from intaglio.cam.gcode import JobSettings, build_program  # noqa: E402
from intaglio.cam.operations import OperationInputs  # noqa: E402
from intaglio.cam.tools import Tool  # noqa: E402
from intaglio.cam.vcarve import vcarve_operation  # noqa: E402

FLAT6 = Tool(name="Flat 6 mm", kind="FLAT", diameter=6.0)
FLAT2 = Tool(name="Flat 2 mm", kind="FLAT", number=2, diameter=2.0)
VBIT = Tool(name="V-bit 60", kind="V", number=3, diameter=12.0, angle=60.0)
SQUARE = np.array([[0.0, 0.0], [40.0, 0.0], [40.0, 40.0], [0.0, 40.0]])
ISLAND = np.array([[15.0, 15.0], [25.0, 15.0], [25.0, 25.0], [15.0, 25.0]])
STOCK = box(-30.0, -30.0, 340.0, 70.0)  # around every case, in XY
MESH_TOP = 7.0  # the stock top over the extruded shapes (6 mm tall)


def letter_loops(x_max=np.inf):
    """The fixture's outlines scaled 5x (those left of x_max mm)."""
    _, loops = lettering.load("words")
    return [5.0 * L for L in loops if 5.0 * L[:, 0].max() < x_max]


def region_of(loops):
    return lettering.even_odd(loops)


# ---------------------------------------------------------------- the G-code and the oracle

def program_pieces(toolpaths, top):
    """Horizontal feed moves below the stock top as XY chords (a, b), from the written G-code."""
    text, _ = build_program(toolpaths, JobSettings(clearance_z=15.0, use_arcs=True))
    moves, _ = gr.parse_program(text, stock_top=top)
    pieces = []
    for mv in moves:
        if mv.code == 0 or abs(mv.end[2] - mv.start[2]) > 1e-6 or mv.end[2] >= top - 1e-3:
            continue
        if mv.code == 1:
            pieces.append((mv.start[:2], mv.end[:2]))
            continue
        c = np.asarray(mv.center)
        r = math.hypot(*(mv.start[:2] - c))
        a0 = math.atan2(mv.start[1] - c[1], mv.start[0] - c[0])
        n = max(4, math.ceil(abs(mv.sweep) * r / 0.2))
        a = a0 + mv.sweep * np.linspace(0.0, 1.0, n + 1)
        pts = c + r * np.column_stack([np.cos(a), np.sin(a)])
        pieces.extend(zip(pts[:-1], pts[1:]))
    assert "G2" in text or "G3" in text, "the case should exercise fitted arcs"
    return pieces


def sides(pieces, material, walls, radius):
    """(mm of chords along `walls` with the material on the right, on the left, {on_right: chords}).

    A chord runs along a wall when its ends and middle are one radius from the wall's outline and
    the tool's edge touches the wall (at the outline point nearest to the middle) beside it, not
    ahead or behind; the material
    is beyond it (the tool's axis is in the air: checked), on the side of the chord that point is on.
    (Probing beyond the edge instead misses the tips of sharp spikes of material.)"""
    outlines = [walls.exterior] + list(walls.interiors) if walls.geom_type == "Polygon" else \
        [ring for g in walls.geoms for ring in [g.exterior, *g.interiors]]
    rings = shapely.MultiLineString(outlines)
    right = left = 0.0
    chords = {True: [], False: []}
    for a, b in pieces:
        d = b - a
        n = float(np.hypot(*d))
        m = 0.5 * (a + b)
        if n < 1e-6 or any(abs(rings.distance(Point(p)) - radius) > 0.05 for p in (a, m, b)):
            continue  # not along a wall
        assert not material.contains(Point(m)), f"the tool's axis at {m} is in the material"
        touch = np.asarray(nearest_points(rings, Point(m))[0].coords[0])
        if abs(float(np.dot(touch - m, d))) > 0.5 * radius * n:
            continue  # the wall is ahead or behind (a cusp in a corner), not beside the tool
        on_right = float(np.dot(touch - m, [d[1], -d[0]])) > 0
        right += n * on_right
        left += n * (not on_right)
        chords[on_right].append((a, b))
    return right, left, chords


def assert_direction(toolpaths, material, walls, radius, climb, outside, top=0.0):
    """Along the walls, all climb (material on the right) or all conventional; the walls' offset
    at the tool radius (outside them or inside) is traced for at least half its length."""
    right, left, chords = sides(program_pieces(toolpaths, top), material, walls, radius)
    traced = walls.buffer(radius if outside else -radius).boundary.length
    assert right + left > 0.5 * traced, f"only {right + left:.1f} of {traced:.1f} mm along the walls"
    wrong = left if climb else right
    assert wrong == 0, (f"{wrong:.2f} of {right + left:.1f} mm along the walls milled the wrong way "
                        f"(material on the right {right:.1f}, on the left {left:.1f}; wrong: {chords[not climb][:3]})")


def curve_case(kind, loops, tool, climb, **params):
    inputs = OperationInputs(loops=loops, stock_min=np.array([*STOCK.bounds[:2], -10.0]),
                             stock_max=np.array([*STOCK.bounds[2:], 0.0]))
    return operations.compute(kind, inputs, tool, dict(depth=2.0, tolerance=0.01, climb=climb, **params))


# ---------------------------------------------------------------- profiles and pockets

SHAPES = {"square": lambda: [SQUARE], "lettering": letter_loops}


@pytest.mark.parametrize("shape", sorted(SHAPES))
@pytest.mark.parametrize("climb", [True, False])
def test_outside_profile(shape, climb):
    loops = SHAPES[shape]()
    part = region_of(loops)
    tool = FLAT6 if shape == "square" else FLAT2
    toolpaths = curve_case("PROFILE", loops, tool, climb, profile_side="OUTSIDE")
    assert_direction(toolpaths, part, part, tool.radius, climb, outside=True)


@pytest.mark.parametrize("shape", sorted(SHAPES))
@pytest.mark.parametrize("climb", [True, False])
def test_inside_profile(shape, climb):
    loops = SHAPES[shape]()
    hole = region_of(loops)
    tool = FLAT6 if shape == "square" else FLAT2
    toolpaths = curve_case("PROFILE", loops, tool, climb, profile_side="INSIDE")
    assert_direction(toolpaths, STOCK.difference(hole), hole, tool.radius, climb, outside=False)


@pytest.mark.parametrize("shape", ["square with island", "lettering"])
@pytest.mark.parametrize("climb", [True, False])
def test_pocket_walls_and_islands(shape, climb):
    loops = [SQUARE, ISLAND] if shape != "lettering" else letter_loops()
    pocket = region_of(loops)  # the lettering's counters are islands
    tool = FLAT6 if shape != "lettering" else FLAT2
    toolpaths = curve_case("POCKET", loops, tool, climb, stepover=0.4 * tool.diameter, offset_count=-1)
    assert_direction(toolpaths, STOCK.difference(pocket), pocket, tool.radius, climb, outside=False)


@pytest.mark.parametrize("shape", sorted(SHAPES))
@pytest.mark.parametrize("climb", [True, False])
def test_vcarve_floor(shape, climb):
    # the floor tool clears the region farther than r0 from the outline (the V-bit cuts the walls)
    loops = SHAPES[shape]()
    depth = 1.0
    r0 = depth * math.tan(math.radians(VBIT.angle / 2))
    inputs = OperationInputs(loops=loops, stock_min=np.array([*STOCK.bounds[:2], -10.0]),
                             stock_max=np.array([*STOCK.bounds[2:], 0.0]))
    floor, _ = vcarve_operation(inputs, VBIT, dict(max_depth=depth, stepover=0.4, tolerance=0.01, climb=climb,
                                                   floor_tool=Tool(name="Flat 1 mm", number=4, diameter=1.0)))
    region = region_of(loops).buffer(-r0, join_style="mitre")
    assert_direction([floor], STOCK.difference(region), region, 0.5, climb, outside=False)


# ---------------------------------------------------------------- waterline and roughing (meshes)

def extruded(region, height, plate=None):
    """A triangle mesh of the XY region extruded from z = 0 to `height`, standing on the
    rectangle `plate` (xmin, ymin, xmax, ymax) at z = 0 when given."""
    V, T = [], []
    if plate is not None:
        x0, y0, x1, y1 = plate
        V.extend([(x0, y0, 0.0), (x1, y0, 0.0), (x1, y1, 0.0), (x0, y1, 0.0)])
        T.extend([(0, 1, 2), (0, 2, 3)])
    polys = list(region.geoms) if region.geom_type == "MultiPolygon" else [region]
    for poly in polys:
        for tri in shapely.constrained_delaunay_triangles(poly).geoms:
            xy = np.asarray(tri.exterior.coords)[:3]
            k = len(V)
            V.extend([(x, y, height) for x, y in xy] + [(x, y, 0.0) for x, y in xy])
            T.extend([(k, k + 1, k + 2), (k + 5, k + 4, k + 3)])
        for ring in [poly.exterior, *poly.interiors]:
            xy = np.asarray(ring.coords)
            for p, q in zip(xy[:-1], xy[1:]):
                k = len(V)
                V.extend([(*p, 0.0), (*q, 0.0), (*q, height), (*p, height)])
                T.extend([(k, k + 1, k + 2), (k, k + 2, k + 3)])
    return np.asarray(V, dtype=np.float64), np.asarray(T, dtype=np.int32)


def mesh_case(kind, region, tool, climb, plate=False, **params):
    lo = np.array([*region.bounds[:2], -1.0]) - [8.0, 8.0, 0.0]
    hi = np.array([*region.bounds[2:], MESH_TOP]) + [8.0, 8.0, 0.0]
    V, T = extruded(region, 6.0, plate=(lo[0] - 5, lo[1] - 5, hi[0] + 5, hi[1] + 5) if plate else None)
    inputs = OperationInputs(vertices=V, triangles=T, stock_min=lo, stock_max=hi)
    return operations.compute(kind, inputs, tool, dict(tolerance=0.01, climb=climb,
                                                       direction="CLIMB" if climb else "CONVENTIONAL", **params))


@pytest.mark.parametrize("shape", ["box", "lettering"])
@pytest.mark.parametrize("climb", [True, False])
def test_waterline(shape, climb):
    part = box(0.0, 0.0, 30.0, 30.0) if shape == "box" else region_of(letter_loops(x_max=100.0))  # "Boa"
    tool = FLAT6 if shape == "box" else FLAT2
    # one layer a level (the loops' direction is the question here, not cam.layers)
    toolpaths = mesh_case("WATERLINE", part, tool, climb, stepdown=3.0, sampling=0.3, max_depth_of_cut=10.0)
    assert_direction(toolpaths, part, part, tool.radius, climb, outside=True, top=MESH_TOP)


@pytest.mark.parametrize("climb", [True, False])
def test_roughing_walls_around_a_box(climb):
    part = box(0.0, 0.0, 30.0, 30.0)
    toolpaths = mesh_case("ROUGHING", part, FLAT6, climb, plate=True, stepdown=2.0, stepover=2.4, stock_to_leave=0.0, sampling=0.5)
    assert_direction(toolpaths, part, part, FLAT6.radius, climb, outside=True, top=MESH_TOP)


# ---------------------------------------------------------------- one-way rasters

@pytest.mark.parametrize("angle", [0.0, 30.0, 90.0, 200.0])
@pytest.mark.parametrize("climb", [True, False])
def test_one_way_raster_keeps_the_next_pass_on_the_climb_side(angle, climb):
    # Each pass leaves the uncut stock on the side where the next pass will run: climb keeps the
    # next pass on the tool's right, conventional on its left. Passes are read from the G-code
    # (the feed moves between rapids).
    x = np.linspace(0.0, 40.0, 41)
    X, Y = np.meshgrid(x, x)
    V = np.column_stack([X.ravel(), Y.ravel(), (2.0 + 0.05 * X + 0.03 * Y).ravel()])
    idx = np.arange(len(V)).reshape(41, 41)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    T = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])]).astype(np.int32)
    inputs = OperationInputs(vertices=V, triangles=T, stock_min=np.array([5.0, 5.0, 0.0]),
                             stock_max=np.array([35.0, 35.0, 5.0]))  # all within one depth of cut
    tool = Tool(name="Ball 3 mm", kind="BALL", diameter=3.0)
    [tp] = operations.compute("RASTER", inputs, tool, dict(stepover=1.5, sampling=0.5, tolerance=0.01, pattern="ONE_WAY",
                                                         raster_angle=angle, climb=climb))
    text, _ = build_program([tp], JobSettings(clearance_z=15.0))
    moves, _ = gr.parse_program(text, stock_top=5.0)
    passes, current = [], []
    for mv in moves:
        if mv.code == 0:
            if current:
                passes.append(current)
            current = []
        elif np.hypot(*(mv.end[:2] - mv.start[:2])) > 1e-6:
            current.append(mv)
    passes.append(current)
    passes = [p for p in passes if p]
    assert len(passes) > 10
    sides = []
    for p, q in zip(passes[:-1], passes[1:]):
        heading = p[-1].end[:2] - p[0].start[:2]
        step = np.mean([m.end[:2] for m in q], axis=0) - np.mean([m.end[:2] for m in p], axis=0)
        sides.append(np.sign(heading[0] * step[1] - heading[1] * step[0]))  # > 0: the next pass on the left
    assert set(sides) == ({-1.0} if climb else {1.0}), sides
