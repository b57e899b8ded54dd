"""V-carve inlays (cam/inlay.py): the plug fits the pocket at the glue gap, judged by brute force.

Both parts' toolpaths are replayed into height maps of their boards (tests/fixtures/
gcode_replay.py: the V-bit's and floor tool's exact shapes swept along every move, numpy only,
exact at each column's centre): the carved surfaces as the passes leave them. The plug's map
is taken on the mirror image of the pocket's columns, mirrored back about the vertical line
through the outlines' bounding box centre and turned over at the height its walls sit the glue
gap g from the pocket's (cam.inlay.fit). The pocket's surface offset outward by g is the upper
envelope of balls of radius g on its columns (brute force over the neighbours within g; on a
grid it can only come out low, by at most cell^2 / (4 g cos^3(90 deg - theta)), the curvature
of the balls' envelope at the walls' feet). Where the plug faces the pocket's walls and floor
(the design eroded by g cos(theta), away from the offset's rounding at the rim) the plug's
surface must be that offset; everywhere on the plug board it must stay at least g away.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

pytest.importorskip("intaglio_native")
shapely = pytest.importorskip("shapely")
from shapely.geometry import Polygon  # noqa: E402

from intaglio.cam import inlay, operations  # noqa: E402
from intaglio.cam.operations import OperationInputs  # noqa: E402
from intaglio.cam.tools import Tool  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fixtures"))
import gcode_replay  # noqa: E402
import lettering  # noqa: E402

TOP = 1.0
ENGINE = 0.012  # the toolpaths' chords (tolerance 0.01) and the V-carve's filtered axis branches
PLUG_FLOOR = Tool(name="flat 0.6", kind="FLAT", diameter=0.6, number=3, flute_length=20.0)


def carve_pair(loops, tool, params, cell):
    """(pocket surface, seated plug surface, cell centres X, Y, fit, plug margin): heights relative
    to the pocket's top on the pocket's columns."""
    pts = np.concatenate(loops)
    fit = inlay.fit(tool, params)
    wall = fit.plug_depth * math.tan(math.radians(tool.angle) / 2)
    margin = params.get("plug_margin") or 2 * wall + 1.0
    pad = margin + 0.5
    lo = np.r_[pts.min(axis=0) - pad, TOP - 10.0]
    hi = np.r_[pts.max(axis=0) + pad, TOP]
    inputs = OperationInputs(loops=loops, stock_min=lo, stock_max=hi)
    maps = []
    x_c = 0.5 * (pts[:, 0].min() + pts[:, 0].max())
    # the plug's backing (its floor) is far from the pocket: a flat end mill clears it quickly
    backing = dict(params, floor_tool=PLUG_FLOOR, stepover=PLUG_FLOOR.radius)
    for kind, (a, b) in (("INLAY_POCKET", (lo, hi)),
                         ("INLAY_PLUG", (np.r_[2 * x_c - hi[0], lo[1:]], np.r_[2 * x_c - lo[0], hi[1:]]))):
        hm = gcode_replay.Heightmap.of_stock(a, b, cell)
        for t in operations.compute(kind, inputs, tool, params if kind == "INLAY_POCKET" else backing):
            gcode_replay.replay_paths(hm, t.tool, [p.points for p in t.passes])
        maps.append(hm)
    pocket, plug = maps
    assert pocket.top.shape == plug.top.shape
    X, Y = pocket.centers()
    P = pocket.top - TOP
    U = fit.seat - (plug.top[:, ::-1] - TOP)  # mirrored back, turned over, seated
    return P, U, X, Y, fit, margin


def offset_up(P, cell, gap):
    """The surface P (on a grid of spacing cell) offset outward by gap: max over the columns within
    gap of P + sqrt(gap^2 - distance^2)."""
    if gap == 0:
        return P.copy()
    n = int(gap / cell)
    out = np.full_like(P, -np.inf)
    ny, nx = P.shape
    for di in range(-n, n + 1):
        for dj in range(-n, n + 1):
            rho2 = (di * di + dj * dj) * cell * cell
            if rho2 > gap * gap:
                continue
            lift = math.sqrt(gap * gap - rho2)
            src = P[max(di, 0):ny + min(di, 0), max(dj, 0):nx + min(dj, 0)] + lift
            dst = out[max(-di, 0):ny + min(-di, 0), max(-dj, 0):nx + min(-dj, 0)]
            np.maximum(dst, src, out=dst)
    return out


def ridge(tool, params):
    """How high the V-bit tip's floor passes leave the ridges between them (cam/vcarve.py)."""
    return params["stepover"] / (2 * math.tan(math.radians(tool.angle) / 2))


def check_fit(region, loops, tool, params, cell, band=None):
    """The plug's surface against the pocket's offset by the glue gap (the V-bit tip's floor
    ridges may lift the pocket's floor, hence its offset); returns (P, U, compared, fit)."""
    P, U, X, Y, fit, margin = carve_pair(loops, tool, params, cell)
    g = fit.glue_gap
    half = math.radians(tool.angle) / 2
    O = offset_up(P, cell, g)
    grid = 0.0 if g == 0 else cell * cell / (4 * g * math.sin(half) ** 3)  # cos(90 deg - theta) = sin(theta)
    facing = region.buffer(-(g * math.cos(half) + 2 * cell))
    if band is not None:  # only the walls: up to where the plug's face begins
        facing = facing.difference(region.buffer(-(band - 2 * cell)))
    inside = shapely.contains_xy(facing, X, Y)
    assert inside.sum() > 100
    err = U[inside] - O[inside]
    assert err.min() >= -(ENGINE + ridge(tool, params)) and err.max() <= ENGINE + grid, (err.min(), err.max())
    # nowhere on the plug board (inside its boundary rectangle) closer than the glue gap
    board = shapely.contains_xy(region.buffer(margin - 2 * cell), X, Y)  # inside the plug's rectangle
    assert (U[board] - O[board]).min() >= -(ENGINE + ridge(tool, params))
    return P, U, X, Y, inside, fit


@pytest.fixture(scope="module")
def words():
    loops = lettering.load("words")[1][:7]  # "Boa" of the demo lettering (the replay's columns are slow)
    return loops, lettering.even_odd(loops)


def test_lettering_plug_fits_its_pocket(words):
    loops, poly = words
    tool = Tool(name="V90", kind="V", diameter=6.0, angle=90.0, flute_length=20.0)
    params = dict(pocket_depth=0.4, glue_gap=0.1, plug_flat_depth=0.3, tolerance=0.01, stepover=0.02)
    P, U, X, Y, inside, fit = check_fit(poly, loops, tool, params, cell=0.03)
    assert P.min() == pytest.approx(-0.4, abs=1e-4)  # the letters are wide enough for a flat floor
    assert fit.start_depth == pytest.approx(0.4 + 0.1 * (math.sqrt(2) - 1))
    assert fit.floor_gap == pytest.approx(0.1)
    floor = inside & shapely.contains_xy(poly.buffer(-0.4 - 0.06), X, Y)  # c >= depth * tan(45 deg)
    gap = U[floor] - P[floor]  # the plug's face g above the floor (its ridges up to ridge() higher)
    assert floor.sum() > 50 and gap.max() <= 0.1 + ENGINE and gap.min() >= 0.1 - ENGINE - ridge(tool, params)


def square(side=6.0):
    return [np.array([[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]]) + 3.0]


def test_square_plug_fits_and_a_shallower_start_widens_only_the_floor_gap():
    loops = square()
    poly = Polygon(loops[0])
    tool = Tool(name="V90", kind="V", diameter=6.0, angle=90.0, flute_length=20.0)
    params = dict(pocket_depth=1.0, glue_gap=0.2, plug_flat_depth=0.5, tolerance=0.01, stepover=0.02)
    check_fit(poly, loops, tool, params, cell=0.04)
    auto = inlay.fit(tool, params).start_depth
    assert auto == pytest.approx(1.0 + 0.2 * (math.sqrt(2) - 1))
    shallower = dict(params, plug_start_depth=auto - 0.3)
    P, U, X, Y, inside, fit = check_fit(poly, loops, tool, shallower, cell=0.04, band=auto - 0.3)
    assert fit.floor_gap == pytest.approx(0.5)
    floor = shapely.contains_xy(poly.buffer(-1.0 - 0.1), X, Y)  # the pocket's floor: c >= depth * tan(45 deg)
    gap = U[floor] - P[floor]
    assert gap.max() <= 0.5 + ENGINE and gap.min() >= 0.5 - ENGINE - ridge(tool, params)
    with pytest.raises(ValueError, match="bottom out"):
        inlay.fit(tool, dict(params, plug_start_depth=auto + 0.1))


def test_the_pocket_refuses_a_floor_tool_that_would_leave_its_corners():
    """A flat floor tool of radius R leaves the pocket floor's inside corners, beyond its reach, at
    the V-bit's wall: the plug's face corners would come closer than the glue gap there (by more
    than 0.05 mm on a 6 mm square with a 1 mm end mill, measured when it was allowed), so the
    plug would bottom out. The pocket refuses one, naming it; the plug's backing may have one."""
    loops = square()
    tool = Tool(name="V90", kind="V", diameter=6.0, angle=90.0, flute_length=20.0)
    flat = Tool(name="flat", kind="FLAT", diameter=1.0, number=2, flute_length=20.0)
    params = dict(pocket_depth=1.0, glue_gap=0.2, plug_flat_depth=0.5, tolerance=0.01, stepover=0.5,
                  floor_tool=flat)
    inputs = OperationInputs(loops=loops, stock_min=np.array([-5.0, -5.0, TOP - 10.0]),
                             stock_max=np.array([17.0, 17.0, TOP]))
    with pytest.raises(ValueError, match="floor tool 'flat' cannot reach the floor's inside corners"):
        operations.compute("INLAY_POCKET", inputs, tool, params)
    floor, plug = operations.compute("INLAY_PLUG", inputs, tool, params)
    assert plug.passes and floor.part == "floor" and floor.tool == flat and floor.passes


def test_parameters_that_cannot_work_are_refused():
    tool = Tool(name="V60", kind="V", diameter=2.0, angle=60.0)
    with pytest.raises(ValueError, match="cone of tool 'V60'"):
        inlay.fit(tool, dict(pocket_depth=1.7, glue_gap=0.2, plug_flat_depth=0.5))
    with pytest.raises(ValueError, match="needs a V-bit"):
        operations.compute("INLAY_PLUG", OperationInputs(loops=square()), Tool(name="flat"), {})
    with pytest.raises(ValueError, match="plug_flat_depth"):
        inlay.fit(tool, dict(pocket_depth=0.5, plug_flat_depth=0.0))


@pytest.mark.slow  # about a minute per polygon (replayed at 0.04 mm); the lettering and the square run in CI
@settings(max_examples=2, deadline=None)
@given(sides=st.integers(3, 7), radius=st.floats(2.5, 4.0), turn=st.floats(0.0, 1.0),
       angle=st.sampled_from([60.0, 90.0]), depth=st.floats(0.3, 1.2),
       gap=st.one_of(st.just(0.0), st.floats(0.1, 0.3)), plug=st.floats(0.2, 0.6))
@example(sides=3, radius=3.5, turn=0.3, angle=60.0, depth=1.0, gap=0.25, plug=0.5)
@example(sides=6, radius=3.0, turn=0.0, angle=90.0, depth=0.5, gap=0.0, plug=0.3)
def test_polygon_plugs_fit(sides, radius, turn, angle, depth, gap, plug):
    a = turn + np.arange(sides) * (2 * np.pi / sides)
    loops = [np.column_stack([radius * np.cos(a), radius * np.sin(a)]) + 10.0]
    tool = Tool(name="V", kind="V", diameter=8.0, angle=angle, flute_length=20.0)
    params = dict(pocket_depth=depth, glue_gap=gap, plug_flat_depth=plug, tolerance=0.01,
                  stepover=0.02 * math.tan(math.radians(angle) / 2))  # floor ridges 0.01 mm
    check_fit(Polygon(loops[0]), loops, tool, params, cell=0.04)
