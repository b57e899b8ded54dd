"""V-carve depth passes (params["stepdown"], cam/vcarve.py), judged by an independent replay:
tests/fixtures/gcode_replay.py lowers a numpy height map of the stock (columns every 0.05 mm)
under the V-bit's and the floor tool's exact shapes along every move, and measures how much of
what the earlier moves left each move removes. No move may remove more than the stepdown, in
either order of the two tools' toolpaths, and the carved surface must be the one-pass carving's.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("intaglio_native")
from intaglio.cam import operations  # noqa: E402
from intaglio.cam.operations import OperationInputs  # noqa: E402
from intaglio.cam.tools import Tool  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fixtures"))
import gcode_replay  # noqa: E402
import lettering  # noqa: E402

TOP = 1.0
LO, HI = np.array([0.0, -1.0, -6.0]), np.array([11.0, 8.0, TOP])
CELL = 0.05
V60 = Tool(name="V60", kind="V", diameter=6.0, angle=60.0, flute_length=20.0)
FLAT = Tool(name="flat", kind="FLAT", diameter=0.2, number=2, flute_length=20.0)
SLACK = 1e-6  # both toolpaths are replayed on the same columns: the bound is exact there


@pytest.fixture(scope="module")
def loops():
    return lettering.load("words")[1][:5]  # "Bo": the replay's columns make the whole text slow


def carve(loops, kind="VCARVE", **params):
    inputs = OperationInputs(loops=loops, stock_min=LO, stock_max=HI)
    return operations.compute(kind, inputs, V60, dict(tolerance=0.01, **params))


def replay(toolpaths, hm=None):
    """Cut the toolpaths in order into a fresh height map (linked passes from where the one
    before ended); (height map, each move's depth of cut, its toolpath's name). A pass that
    knows the material above its start (Pass.entry_top) is checked against the map first."""
    hm = hm or gcode_replay.Heightmap.of_stock(LO, HI, CELL)
    depths, names = [], []
    for tp in toolpaths:
        here, batch = None, []
        for p in tp.passes:
            if p.entry_top is not None:
                depths.append(gcode_replay.replay_paths(hm, tp.tool, batch))
                batch = []
                assert drop(hm, tp.tool, p.points[0, :2]) <= p.entry_top + SLACK, tp.name
            batch.append(np.vstack([here[None, :], p.points]) if (p.linked and here is not None) else p.points)
            here = p.points[-1]
        depths.append(gcode_replay.replay_paths(hm, tp.tool, batch))
        names += [tp.name] * (sum(map(len, depths)) - len(names))
    return hm, np.concatenate(depths), names


def drop(hm, tool, xy):
    """The lowest tip height at xy above which the tool touches none of the height map's columns."""
    ny, nx = hm.top.shape
    xs, ys = hm.x0 + (np.arange(nx) + 0.5) * hm.dx, hm.y0 + (np.arange(ny) + 0.5) * hm.dy
    R = tool.radius
    i0, i1 = np.searchsorted(ys, [xy[1] - R, xy[1] + R])
    j0, j1 = np.searchsorted(xs, [xy[0] - R, xy[0] + R])
    d = np.hypot(xs[None, j0:j1] - xy[0], ys[i0:i1, None] - xy[1])
    m = d <= R
    top = hm.top[i0:i1, j0:j1]
    return float((top[m] - gcode_replay.as_shape(tool).height(d[m])).max()) if m.any() else -np.inf


@pytest.mark.parametrize("params", [
    dict(max_depth=0.6, stepdown=0.2, stepover=0.1),                  # V-bit tip floor, 3 passes
    dict(max_depth=0.6, stepdown=0.25, stepover=0.08, floor_tool=FLAT),  # flat floor tool, 3 passes
    dict(max_depth=0.0, stepdown=0.3),                                # prism carving, no floor
    dict(kind="INLAY_PLUG", pocket_depth=0.4, glue_gap=0.1, plug_flat_depth=0.3, stepdown=0.25,
         stepover=0.15, floor_tool=FLAT),                               # a plug: its carving starts below the top
], ids=["tip-floor", "floor-tool", "prism", "inlay-plug"])
def test_no_pass_deeper_than_stepdown_and_the_same_carving(loops, params):
    one = carve(loops, **{k: v for k, v in params.items() if k != "stepdown"})
    passes = carve(loops, **params)
    stepdown = params["stepdown"]
    reference, ref_depth, _ = replay(one)
    assert ref_depth.max() > 2 * stepdown  # in one pass the carving is deeper than two stepdowns
    for order in (passes, passes[::-1])[:len(passes)]:  # the export writes the floor tool's first; either way
        hm, depth, names = replay(order)
        worst = int(np.argmax(depth))
        assert depth[worst] <= stepdown + SLACK, f"a move of '{names[worst]}' cuts {depth[worst]:.4f} mm deep"
        assert np.abs(hm.top - reference.top).max() <= 1e-9  # the carved surface is the one-pass carving's
    # every pass below the first is at most one stepdown below the material at its start
    vbit = passes[-1]
    z = np.concatenate([p.points[:, 2] for p in vbit.passes])
    assert z.min() == pytest.approx(min(p.points[:, 2].min() for p in one[-1].passes))
    assert sum(p.entry_top is not None for p in vbit.passes) > 0


def test_stepdown_zero_or_deeper_than_the_carving_is_one_pass(loops):
    base = carve(loops, max_depth=0.6, stepover=0.05)
    for stepdown in (0.0, 0.6, 5.0):
        again = carve(loops, max_depth=0.6, stepover=0.05, stepdown=stepdown)
        for a, b in zip(base, again):
            assert len(a.passes) == len(b.passes)
            assert all(np.array_equal(p.points, q.points) and p.linked == q.linked and q.entry_top is None
                       for p, q in zip(a.passes, b.passes))


def test_negative_stepdown_is_refused(loops):
    with pytest.raises(ValueError, match="stepdown"):
        carve(loops, max_depth=0.6, stepdown=-1.0)
