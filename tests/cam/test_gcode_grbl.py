"""Our grbl programs, read by grbl 1.1's own G-code parser (tests/fixtures/grbl_parser.py).

Every grbl program the tests write passes: every operation kind (3D roughing, raster,
rest, pencil, waterline, steep and shallow, profile with tabs, pocket, engraving, V-carve
with a floor tool) in one job with tool changes, in mm and inches, with plunge and
ramp entries, with arc fitting on and off, with and without tool-change
pauses; the jobs of tests/cam/test_gcode.py and test_gcode_rs274.py; random
paths (the rs274 property test's strategy). The validator itself must
reject known-bad lines, so these tests can fail.
"""
from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "fixtures"))
sys.path.insert(0, str(HERE))
import dropcutter_reference  # noqa: E402
from grbl_parser import gvalidate, is_pause  # noqa: E402
import lettering  # noqa: E402
import test_gcode  # noqa: E402
import test_gcode_rs274  # noqa: E402

from cam import operations  # noqa: E402
from cam.gcode import PLUNGE, RAMP, JobSettings, build_program  # noqa: E402
from cam.operations import OperationInputs  # noqa: E402
from cam.toolpath import Pass, Toolpath  # noqa: E402
from cam.tools import Tool  # noqa: E402

# ---------------------------------------------------------------- a job of every kind
TOP = 1.0


@pytest.fixture(scope="module")
def every_kind():
    """One toolpath (or two: V-carve's floor) of each operation kind, with six tools."""
    V, T = dropcutter_reference.relief(21, size=24.0, amplitude=0.6)
    mesh = OperationInputs(vertices=V, triangles=T, stock_min=np.array([0.0, 0.0, -5.0]),
                           stock_max=np.array([24.0, 24.0, 4.0]))
    _, loops = lettering.load("words")
    letters = OperationInputs(loops=loops[:5], stock_min=np.array([-5.0, -5, -10]), stock_max=np.array([80.0, 20, TOP]))
    a = np.linspace(0.0, 2 * np.pi, 73)[:-1]
    plate = OperationInputs(loops=[np.array([[0.0, 0.0], [30.0, 0.0], [30.0, 20.0], [0.0, 20.0]]),
                                   np.column_stack([15 + 4 * np.cos(a), 10 + 4 * np.sin(a)])],
                            stock_min=np.array([-5.0, -5, -10]), stock_max=np.array([35.0, 25, TOP]))
    ball = Tool(name="ball 3", kind="BALL", number=1, diameter=3.0, feed=1500.0, plunge_feed=400.0)
    bull = Tool(name="bull 4 r1", kind="BULL", number=2, diameter=4.0, corner_radius=1.0, feed=1200.0)
    mill = Tool(name="flat 0.8", kind="FLAT", number=3, diameter=0.8, feed=600.0, plunge_feed=150.0)
    vbit = Tool(name="V 60", kind="V", number=4, diameter=6.0, angle=60.0, feed=800.0, plunge_feed=200.0)
    floor = Tool(name="flat 0.3", kind="FLAT", number=5, diameter=0.3, feed=400.0, plunge_feed=100.0)
    surface = {"sampling": 1.0, "tolerance": 0.02, "stock_to_leave": 0.0, "limit_depth": False}
    tps = [
        *operations.compute("RASTER", mesh, ball, dict(surface, stepover=1.5, raster_angle=30.0, pattern="ZIGZAG")),
        *operations.compute("WATERLINE", mesh, bull, dict(surface, stepdown=2.0)),
        *operations.compute("STEEP_SHALLOW", mesh, ball, dict(surface, steep_angle=40.0, stepdown=2.0, stepover=2.0,
                                                               raster_angle=0.0, pattern="ZIGZAG")),
        *operations.compute("PROFILE", plate, mill, dict(depth=1.5, stepdown=0.5, profile_side="OUTSIDE",
                                                          tolerance=0.005, tabs=2, tab_width=0.5, tab_height=0.5)),
        *operations.compute("POCKET", letters, mill, dict(depth=0.6, stepdown=0.3, offset_count=-1, stepover=0.3,
                                                         tolerance=0.005)),
    ]
    vc = operations.compute("VCARVE", letters, vbit, dict(max_depth=0.25, stepover=0.1, tolerance=0.005,
                                                           floor_tool=floor))
    x = np.linspace(0.0, 30.0, 61)
    lines = OperationInputs(paths=[np.column_stack([x, 10 + 3 * np.sin(x / 4), np.full(len(x), TOP)])],
                            loops=loops[:2], stock_min=letters.stock_min, stock_max=letters.stock_max)
    tps += operations.compute("ENGRAVE", lines, vbit, dict(depth=0.4, stepdown=0.15, tolerance=0.005))
    assert [tp.part for tp in vc] == ["floor", ""]  # the floor tool's clearing first
    tps += vc
    inlay = dict(pocket_depth=0.25, glue_gap=0.05, plug_flat_depth=0.2, stepover=0.1, tolerance=0.005,
                 floor_tool=floor)
    for kind in ("INLAY_POCKET", "INLAY_PLUG"):  # the pocket's floor is the V-bit's (no floor tool)
        tps += operations.compute(kind, letters, vbit, inlay if kind == "INLAY_PLUG" else
                                  {k: v for k, v in inlay.items() if k != "floor_tool"})
    # the relief's roughing first, then its rest and pencil passes after the finishes
    [rough] = operations.compute("ROUGHING", mesh, bull, dict(surface, stepdown=2.0, stepover=1.6, stock_to_leave=0.3))
    small = Tool(name="ball 1", kind="BALL", number=6, diameter=1.0, feed=800.0, plunge_feed=200.0)
    after = OperationInputs(**{**vars(mesh), "previous_toolpaths": [rough, tps[0]]})
    tps = [rough] + tps[:3] + [
        *operations.compute("REST", after, small, dict(surface, stepover=0.5, rest_threshold=0.05)),
        *operations.compute("PENCIL", after, small, dict(surface)),
    ] + tps[3:]
    for tp in tps:
        tp.safe_z = 6.0
        assert tp.passes, tp.name
    assert {tp.kind for tp in tps} - {""} == set(operations.KINDS)  # (the V-carve floor has none)
    return tps


@pytest.mark.parametrize("arcs", [True, False], ids=["arcs", "lines"])
@pytest.mark.parametrize("entry", [PLUNGE, RAMP])
@pytest.mark.parametrize("units", ["MM", "INCH"])
def test_every_operation_kind_passes_grbl(every_kind, units, entry, arcs, tmp_path):
    settings_ = JobSettings(post="grbl", units=units, entry=entry, use_arcs=arcs, clearance_z=10.0,
                            ramp_angle=5.0, ramp_height=1.0, program_zero=(0.0, 0.0, TOP), spindle_dwell=1.0, end_position=(0.0, 0.0))
    text, info = build_program(every_kind, settings_)
    # floor tools cut before their V-bits: engrave V, floor, V (V-carve), V (pocket), floor, V (plug)
    assert info.tool_changes == 10 and text.count("\nM0\n") == 10
    assert (info.arc_moves > 0) == arcs
    if entry == RAMP:
        assert "G1" in text
    assert gvalidate(text, tmp_path) == info.line_count


def test_without_pauses_or_merging_passes_grbl(every_kind, tmp_path):
    text, info = build_program(every_kind, JobSettings(post="grbl", tool_change_pause=False, merge_lines=False,
                                                      use_arcs=False, arc_tolerance=0.01, clearance_z=10.0))
    assert "\nM0\n" not in text
    gvalidate(text, tmp_path)


# ------------------------------------------------------- the other tests' programs
@pytest.mark.parametrize("entry", [PLUNGE, RAMP])
@pytest.mark.parametrize("units", ["MM", "INCH"])
def test_gcode_test_jobs_pass_grbl(units, entry, tmp_path):
    """The programs of tests/cam/test_gcode.py (small job, dwell, end position, no pauses)."""
    for extra in ({"spindle_dwell": 1.5, "end_position": (0, 0)}, {"tool_change_pause": False}, {}):
        text = build_program(test_gcode.small_job(), JobSettings(post="grbl", units=units, entry=entry, **extra))[0]
        gvalidate(text, tmp_path)


@pytest.mark.parametrize("entry", [PLUNGE, RAMP])
@pytest.mark.parametrize("units", ["MM", "INCH"])
def test_rs274_test_job_passes_grbl(units, entry, tmp_path):
    """tests/cam/test_gcode_rs274.py's representative job, with its settings and program zero."""
    zero = (12.5, -3.25, -2.5) if units == "INCH" else (0.0, 0.0, 0.0)
    job = test_gcode_rs274.representative_job()
    for arcs in (True, False):
        settings_ = JobSettings(post="grbl", units=units, entry=entry, clearance_z=12.0, ramp_angle=5.0,
                                ramp_height=1.5, program_zero=zero, use_arcs=arcs)
        gvalidate(build_program(job, settings_)[0], tmp_path)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                   HealthCheck.function_scoped_fixture])
@given(passes=st.lists(test_gcode_rs274.random_pass(), min_size=1, max_size=3), units=st.sampled_from(["MM", "INCH"]),
       entry=st.sampled_from([PLUNGE, RAMP]), linked=st.booleans(),
       zero=st.tuples(st.floats(-20, 20), st.floats(-20, 20), st.floats(-5, 5)))
def test_random_paths_pass_grbl(tmp_path, passes, units, entry, linked, zero):
    tool = Tool(name="t", number=3, diameter=3.0, feed=700.0, plunge_feed=150.0)
    tp = Toolpath("random", tool, [Pass(p, linked=linked and k > 0) for k, p in enumerate(passes)], safe_z=2.0)
    s = JobSettings(post="grbl", units=units, entry=entry, program_zero=zero, clearance_z=6.0, ramp_angle=10.0)
    gvalidate(build_program([tp], s)[0], tmp_path)


# ------------------------------------------------------------- the validator itself
@pytest.mark.parametrize("line, code", [
    ("T1 M6", 20),  # no tool changer
    ("G64 P0.01", 20),  # no path blending
    ("G2 X5 Y0 I1 J1", 33),  # end point off the arc's circle
    ("G1 X1 Y2 X3", 25),
    ("G20 G21", 21),
    ("G1 X1." + "0" * 90, 11),  # grbl's line buffer (comments and spaces do not count)
])
def test_grbl_rejects_known_bad_lines(line, code, tmp_path):
    good = "G21 G90 G17 G94\nG0 Z5\nG1 X1 F100\n"
    assert gvalidate(good + "M2\n", tmp_path) == 4
    with pytest.raises(AssertionError, match=rf"grbl rejected line 4 '{re.escape(line)}' with error:{code} "):
        gvalidate(good + line + "\nM2\n", tmp_path)


def test_pauses_become_comments(tmp_path):
    """M0 waits for a cycle start in the validator; the lines stay, as comments."""
    assert gvalidate("G21\nM0\nG0 X1\nm1 (pause)\nM2\n", tmp_path) == 5
    assert is_pause("M00") and is_pause("m1 (x)") and not is_pause("M3") and not is_pause("M30")
