"""cam.operations: the kinds, their strategies (cam.strategies) and what compute() returns."""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("intaglio_native")

from intaglio.cam import operations  # noqa: E402
from intaglio.cam.operations import OperationInputs  # noqa: E402
from intaglio.cam.strategies import STRATEGIES  # noqa: E402
from intaglio.cam.tools import Tool  # noqa: E402

SQUARE = [np.array([[0.0, 0.0], [12.0, 0.0], [12.0, 12.0], [0.0, 12.0]])]
VBIT = Tool(name="V90", kind="V", diameter=6.0, angle=90.0, number=1)
FLAT = Tool(name="flat 1", kind="FLAT", diameter=1.0, number=2)


def test_every_kind_has_its_strategy_and_is_available():
    assert set(STRATEGIES) == set(operations.KINDS)
    assert operations.available_kinds() == list(operations.KINDS)
    assert operations.unavailable_reason("DRILL") == "unknown operation kind 'DRILL'"
    with pytest.raises(ValueError, match="unknown operation kind 'DRILL'"):
        operations.compute("DRILL", OperationInputs(loops=SQUARE), FLAT, {})


def test_compute_returns_the_toolpaths_in_cutting_order_named_after_the_operation():
    inputs = OperationInputs(loops=SQUARE, stock_min=np.array([-5.0, -5.0, -10.0]),
                             stock_max=np.array([17.0, 17.0, 0.0]))
    params = dict(max_depth=1.0, stepover=0.4, tolerance=0.01)
    [own] = operations.compute("VCARVE", inputs, VBIT, params, name="Sign")
    assert (own.name, own.part, own.kind, own.tool) == ("Sign", "", "VCARVE", VBIT)
    floor, own = operations.compute("VCARVE", inputs, VBIT, dict(params, floor_tool=FLAT), name="Sign")
    assert (floor.name, floor.part, floor.kind, floor.tool) == ("Sign (floor)", "floor", "VCARVE", FLAT)
    assert (own.name, own.part, own.tool) == ("Sign", "", VBIT)
    assert floor.passes and own.passes
    # the floor is cleared at the depth limit, the V-bit's walls rise from it
    assert min(p.points[:, 2].min() for p in floor.passes) == pytest.approx(-1.0)
    [profile] = operations.compute("PROFILE", inputs, FLAT, dict(depth=1.0), name="Outline")
    assert (profile.name, profile.part) == ("Outline", "")


def test_the_flute_reach_is_checked_on_every_toolpath():
    short = Tool(name="Short flat", kind="FLAT", diameter=1.0, number=2, flute_length=0.5)
    inputs = OperationInputs(loops=SQUARE, stock_min=np.array([-5.0, -5.0, -10.0]),
                             stock_max=np.array([17.0, 17.0, 0.0]))
    with pytest.raises(ValueError, match="operation 'Sign': it cuts 1 mm below the stock top, deeper than the "
                                         "0.5 mm flute length of tool 'Short flat'"):
        operations.compute("VCARVE", inputs, VBIT, dict(max_depth=1.0, stepover=0.4, floor_tool=short), name="Sign")
