"""Nothing silent, nothing unbounded (issue 17): absurd values and work without bounds are
refused in the user's terms, quickly; a fuzz over random settings of every operation kind
finishes or refuses, and never returns NaN, infinity or a point beyond the stock."""
from __future__ import annotations

import math
import time
import zlib

import numpy as np
import pytest

from intaglio.cam import operations
from intaglio.cam.gcode import JobSettings, build_program
from intaglio.cam.operations import OperationInputs
from intaglio.cam.toolpath import Pass, Toolpath
from intaglio.cam.tools import Tool


def bump(size=20.0, n=41, height=4.0):
    x = np.linspace(0.0, size, n)
    X, Y = np.meshgrid(x, x)
    Z = height * np.exp(-((X - size / 2) ** 2 + (Y - size / 2) ** 2) / (2 * (size / 6) ** 2))
    V = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    i = np.arange(n - 1)
    a = (i[:, None] * n + i[None, :]).ravel()
    T = np.concatenate([np.column_stack([a, a + 1, a + n + 1]), np.column_stack([a, a + n + 1, a + n])])
    return V, T.astype(np.int32)


def mesh_inputs(size=20.0):
    V, T = bump(size)
    return OperationInputs(vertices=V, triangles=T, stock_min=np.array([0.0, 0.0, -1.0]),
                           stock_max=np.array([size, size, 5.0]))


SQUARE = np.array([[0.0, 0.0], [40.0, 0.0], [40.0, 40.0], [0.0, 40.0]])


def curve_inputs():
    return OperationInputs(loops=[SQUARE], stock_min=np.array([-10.0, -10.0, -30.0]),
                           stock_max=np.array([50.0, 50.0, 0.0]))


def refused_quickly(call, match):
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match=match):
        call()
    assert time.perf_counter() - t0 < 30.0


# ---------------------------------------------------------------- the cases of issue 17

def test_raster_stepover_typed_as_zero_is_refused_with_the_numbers():
    # a 50 mm model at a stepover of 0.0001 mm ran for minutes and filled 5.7 GB
    refused_quickly(lambda: operations.compute("RASTER", mesh_inputs(50.0), Tool(kind="BALL", diameter=3.0),
                                               dict(stepover=0.0001, sampling=0.2)),
                    r"raster: these settings make about .* drop points, more than .*raise the stepover")


def test_waterline_stepdown_and_sampling_without_bounds_are_refused():
    ball = Tool(kind="BALL", diameter=3.0)
    refused_quickly(lambda: operations.compute("WATERLINE", mesh_inputs(), ball, dict(stepdown=1e-5)),
                    r"waterline: .* levels, .*raise the stepdown")
    refused_quickly(lambda: operations.compute("WATERLINE", mesh_inputs(), ball, dict(stepdown=1.0, sampling=1e-6)),
                    r"waterline: .* loop points, .*raise the sampling")


def test_pocket_roughing_and_floor_stepovers_without_bounds_are_refused():
    flat = Tool(kind="FLAT", diameter=3.0)
    refused_quickly(lambda: operations.compute("POCKET", curve_inputs(), flat, dict(stepover=1e-5, depth=1.0)),
                    r"pocket: .* offset loops")
    refused_quickly(lambda: operations.compute("ROUGHING", mesh_inputs(), Tool(kind="FLAT", diameter=6.0),
                                               dict(stepdown=1e-4, stepover=2.0)),
                    r"3D roughing: .* levels")
    vbit = Tool(kind="V", diameter=12.0, angle=60.0)
    refused_quickly(lambda: operations.compute("VCARVE", curve_inputs(), vbit,
                                               dict(max_depth=1.0, stepover=1e-6, floor_tool=flat)),
                    r"V-carve: .* floor offset loops")


def test_absurd_tools_are_refused():
    for tool, match in ((Tool(name="Huge", diameter=3.4e38), "tool 'Huge': diameter must be"),
                        (Tool(name="Inf", diameter=math.inf), "tool 'Inf': diameter is not a finite"),
                        (Tool(name="Long", flute_length=1e4), "tool 'Long': flute length must be")):
        with pytest.raises(ValueError, match=match):
            operations.compute("PROFILE", curve_inputs(), tool, dict(depth=1.0))


def test_feeds_that_would_round_to_zero_are_refused_at_export():
    path = Toolpath(name="Profile", tool=Tool(name="Slow", feed=1e-6),
                    passes=[Pass(np.array([[0.0, 0.0, -1.0], [10.0, 0.0, -1.0]]))], safe_z=5.0)
    with pytest.raises(ValueError, match=r"toolpath 'Profile': tool 'Slow': feed rate 1e-06 mm/min is outside"):
        build_program([path], JobSettings(units="INCH"))
    spin = Toolpath(name="Profile", tool=Tool(name="Spin", spindle_rpm=0.2), passes=path.passes, safe_z=5.0)
    with pytest.raises(ValueError, match="spindle speed 0.2 rpm"):
        build_program([spin], JobSettings())


def test_depth_beyond_the_flute_length_is_refused():
    tool = Tool(name="Short", kind="FLAT", diameter=3.0, flute_length=20.0)
    inputs = OperationInputs(loops=[SQUARE], stock_min=np.array([-10.0, -10.0, -20000.0]),
                             stock_max=np.array([50.0, 50.0, 0.0]))
    refused_quickly(lambda: operations.compute("PROFILE", inputs, tool, dict(depth=10000.0, stepdown=5000.0)),
                    r"Profile: it cuts 10000 mm below the stock top, deeper than the 20 mm flute length of tool "
                    r"'Short'")
    operations.compute("PROFILE", inputs, tool, dict(depth=20.0))  # exactly the flutes: fine


# ---------------------------------------------------------------- the fuzz

TOOLS = {
    "FLAT": lambda r: Tool(name="Fuzz flat", kind="FLAT", diameter=float(r.choice([0.5, 3.0, 6.0, 30.0]))),
    "BALL": lambda r: Tool(name="Fuzz ball", kind="BALL", diameter=float(r.choice([1.0, 3.0, 6.0]))),
    "BULL": lambda r: Tool(name="Fuzz bull", kind="BULL", diameter=6.0, corner_radius=float(r.choice([0.5, 1.0, 3.0]))),
    "V": lambda r: Tool(name="Fuzz V", kind="V", diameter=12.0, angle=float(r.choice([30.0, 60.0, 90.0, 150.0]))),
    "TAPERED": lambda r: Tool(name="Fuzz tapered", kind="TAPERED", diameter=3.175, tip_radius=0.25,
                              taper_angle=float(r.choice([2.0, 5.0, 15.0]))),
}
# Sensible settings, and in three seeds out of five one or two absurd values (the UI's minimums
# are 0 or 1e-4; NaN, negatives and 1e6 come from scripts). Tiny stepovers and samplings are the
# budget tests' (above): legitimate but slow until the budget refuses them.
SENSIBLE_LENGTHS = [0.3, 1.0, 2.5, 7.0]
ABSURD = [0.0, -1.0, 1e6, math.nan]
NUMERIC = ("stepover", "sampling", "tolerance", "stock_to_leave", "stepdown", "depth", "max_depth", "steep_angle",
           "overlap", "tab_width", "tab_height", "rest_threshold", "pencil_angle", "max_depth_of_cut", "ramp_angle",
           "raster_angle", "offset_count", "tabs", "pocket_depth", "glue_gap", "plug_start_depth", "plug_flat_depth",
           "plug_margin")


def fuzz_params(r, kind):
    def pick(values):
        return values[int(r.integers(len(values)))]

    p = dict(stepover=pick(SENSIBLE_LENGTHS), sampling=pick([0.2, 0.5, 1.0]), tolerance=pick([0.01, 0.05]),
             raster_angle=pick([0.0, 15.0, 45.0, 90.0, 200.0, -30.0]), pattern=pick(["ZIGZAG", "ONE_WAY"]),
             climb=bool(r.integers(2)), stock_to_leave=pick([0.0, 0.0, 0.2, 1.0]), stepdown=pick(SENSIBLE_LENGTHS),
             depth=pick(SENSIBLE_LENGTHS), max_depth=pick(SENSIBLE_LENGTHS), steep_angle=pick([30.0, 45.0, 60.0]),
             overlap=pick([0.0, 10.0]), direction=pick(["CLIMB", "CONVENTIONAL"]),
             profile_side=pick(["OUTSIDE", "INSIDE", "ON"]), offset_count=pick([-1, 1, 3]), tabs=pick([0, 2]),
             tab_width=pick([3.0, 0.0]), tab_height=pick([1.0, 0.0]), rest_threshold=pick([0.1, 0.5]),
             pencil_angle=pick([10.0, 20.0, 60.0]), max_depth_of_cut=pick([1.0, 3.0, 100.0]),
             off_model=pick(["SKIP", "STOCK_TOP", "FLOOR"]), ramp_angle=pick([3.0, 10.0]),
             pocket_depth=pick(SENSIBLE_LENGTHS), glue_gap=pick([0.0, 0.1, 0.5]),
             plug_start_depth=pick([0.0, 0.0, 0.5, 2.0]), plug_flat_depth=pick(SENSIBLE_LENGTHS),
             plug_margin=pick([0.0, 0.0, 3.0]))
    if kind == "ROUGHING":
        p["stepover"] = pick([0.5, 2.0, 4.0])
    if r.random() < 0.6:
        for key in r.choice(NUMERIC, size=int(r.integers(1, 3)), replace=False):
            p[str(key)] = pick(ABSURD) if key not in ("offset_count", "tabs") else pick([0, -5, 10**6])
    return p


def assert_sane(toolpaths, inputs, tool, params):
    """Finite points, above the stock's bottom and below the safe height, and no farther beyond the
    stock's sides than the tool can still touch it (its radius plus stock to leave: a waterline
    round the model's foot) plus 1 mm (roughing's lead-ins start r + 1 mm outside the stock)."""
    lo, hi = np.asarray(inputs.stock_min), np.asarray(inputs.stock_max)
    leave = params.get("stock_to_leave", 0.0)
    reach = tool.radius + (leave if math.isfinite(leave) and leave > 0 else 0.0) + 1.0 + 1e-6
    for path in toolpaths:
        for p in path.passes:
            pts = np.asarray(p.points)
            assert np.isfinite(pts).all(), "a point is not finite"
            assert (pts[:, :2] >= lo[:2] - reach).all() and (pts[:, :2] <= hi[:2] + reach).all(), \
                "a point beyond the stock, farther than the tool reaches"
            assert (pts[:, 2] >= lo[2] - 1e-6).all(), "a point below the stock's bottom"
        if path.passes:
            assert math.isfinite(path.safe_z)
            assert path.safe_z >= max(float(p.points[:, 2].max()) for p in path.passes) - 1e-9


@pytest.mark.parametrize("case", range(5))
@pytest.mark.parametrize("kind", list(operations.KINDS))
def test_fuzz_every_kind_finishes_or_refuses(kind, case):
    # Each kind's cases are its own (seeded by its name): a new kind changes no other kind's.
    seed = zlib.crc32(kind.encode()) + case
    r = np.random.default_rng(seed)
    tool_kind = {"ROUGHING": "FLAT", "VCARVE": "V", "POCKET": "FLAT", "PROFILE": "FLAT", "INLAY_POCKET": "V",
                 "INLAY_PLUG": "V"}.get(kind) if r.random() < 0.7 else None
    tool = TOOLS[tool_kind or str(r.choice(sorted(TOOLS)))](r)
    inputs = mesh_inputs() if operations.KINDS[kind].source == "MESH" else curve_inputs()
    params = fuzz_params(r, kind)
    if kind in operations.FLOOR_TOOL_KINDS and r.random() < 0.5:
        params["floor_tool"] = Tool(name="Fuzz floor", kind="FLAT", diameter=float(r.choice([1.0, 3.0])))
    if kind == "REST":
        inputs.previous_toolpaths = operations.compute("RASTER", mesh_inputs(), Tool(kind="BALL", diameter=6.0),
                                                       dict(stepover=1.5, sampling=0.5))
    t0 = time.perf_counter()
    try:
        toolpaths = operations.compute(kind, inputs, tool, params)
    except (ValueError, RuntimeError) as exc:
        message = str(exc)
        assert len(message) > 15 and "Traceback" not in message, message
        outcome = f"refused: {message[:100]}"
    else:
        assert_sane(toolpaths, inputs, tool, params)
        own = toolpaths[-1]  # the operation's own toolpath (a V-carve's floor comes first)
        assert [tp.part for tp in toolpaths[:-1]] == ["floor"] * (len(toolpaths) - 1) and own.part == ""
        outcome = f"{len(own.passes)} passes" + (f" ({own.empty_reason})" if not own.passes else "")
        assert own.passes or own.empty_reason, "no passes and no reason"
    took = time.perf_counter() - t0  # reported, not asserted: the budgets (cam.params) bound the work
    print(f"\nseed {seed} {kind} {tool.kind} {took:.2f} s: {outcome}")
