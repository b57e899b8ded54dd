"""Climb and conventional milling for profiles and pockets (issue 14), judged from the part.

The oracle does not use the code's orientation helpers: for each move of a pass that runs
along a wall (the tool's edge on the part's outline), it looks a little beyond the tool's
edge to the right and to the left of the moving tool and asks shapely which of the two
points lies in the material (the part for an outside profile, the stock around a hole or
pocket, the island in a pocket). Climb milling with an M3 spindle keeps it on the right.
"""
from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import Point, Polygon

from intaglio.cam import operations
from intaglio.cam.operations import OperationInputs
from intaglio.cam.tools import Tool

TOOL = Tool(name="Flat 6 mm", kind="FLAT", diameter=6.0)
SQUARE = np.array([[0.0, 0.0], [40.0, 0.0], [40.0, 40.0], [0.0, 40.0]])
ISLAND = np.array([[15.0, 15.0], [25.0, 15.0], [25.0, 25.0], [15.0, 25.0]])


def compute(kind, loops, **params):
    inputs = OperationInputs(loops=loops, stock_min=np.array([-20.0, -20.0, -10.0]),
                             stock_max=np.array([60.0, 60.0, 0.0]))
    return operations.compute(kind, inputs, TOOL, dict(depth=2.0, tolerance=0.01, **params))


def sides(toolpath, material, wall):
    """(moves with the material on the right, on the left) over the passes along `wall`."""
    right = left = 0
    reach = TOOL.radius + 0.5
    for p in toolpath.passes:
        pts = p.points[:, :2]
        for a, b in zip(pts[:-1], pts[1:]):
            d = b - a
            n = float(np.hypot(*d))
            m = 0.5 * (a + b)
            if n < 1e-6 or abs(wall.exterior.distance(Point(m)) - TOOL.radius) > 0.05 and \
                    all(abs(Polygon(h).exterior.distance(Point(m)) - TOOL.radius) > 0.05 for h in wall.interiors):
                continue
            r = np.array([d[1], -d[0]]) / n
            in_r = material.contains(Point(m + reach * r))
            in_l = material.contains(Point(m - reach * r))
            right += in_r and not in_l
            left += in_l and not in_r
    return right, left


@pytest.mark.parametrize("climb", [True, False])
def test_outside_profile(climb):
    tp = compute("PROFILE", [SQUARE], profile_side="OUTSIDE", climb=climb)
    part = Polygon(SQUARE)
    right, left = sides(tp, part, part)
    assert right + left > 0
    assert (left, right)[not climb] == 0, (right, left)


@pytest.mark.parametrize("climb", [True, False])
def test_inside_profile(climb):
    tp = compute("PROFILE", [SQUARE], profile_side="INSIDE", climb=climb)
    hole = Polygon(SQUARE)
    stock = Polygon([(-20, -20), (60, -20), (60, 60), (-20, 60)], [SQUARE.tolist()])
    right, left = sides(tp, stock, hole)
    assert right + left > 0
    assert (left, right)[not climb] == 0, (right, left)


@pytest.mark.parametrize("climb", [True, False])
def test_pocket_walls_and_island(climb):
    tp = compute("POCKET", [SQUARE, ISLAND], stepover=2.4, offset_count=-1, climb=climb)
    pocket = Polygon(SQUARE, [ISLAND.tolist()])
    material = Polygon([(-20, -20), (60, -20), (60, 60), (-20, 60)], [SQUARE.tolist()]).union(Polygon(ISLAND))
    right, left = sides(tp, material, pocket)
    assert right + left > 0
    assert (left, right)[not climb] == 0, (right, left)
