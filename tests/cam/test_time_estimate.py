"""The machining time estimate (cam/estimate.py, through cam/gcode.py's ProgramInfo) against a
time integrated independently from LinuxCNC's interpreter's canonical moves of the same program
(tests/fixtures/rs274_time.py), on real operations: an outside profile of lettering and a circle
(arcs), a pocket, a raster finish over a bump and a V-carve, with four tool changes; per
toolpath and for the job, in mm and inches, plunge and ramp entries, three posts. The rapids
the estimate draws are the traverses rs274 sees."""
from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("intaglio_native")

from intaglio.cam import operations  # noqa: E402
from intaglio.cam.estimate import Motion, format_minutes, travel_length  # noqa: E402
from intaglio.cam.gcode import JobSettings, build_program  # noqa: E402
from intaglio.cam.operations import OperationInputs  # noqa: E402
from intaglio.cam.tools import Tool  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fixtures"))
import lettering  # noqa: E402
import rs274_time  # noqa: E402

if rs274_time.RS274 is None:
    if os.environ.get("CI"):
        raise RuntimeError("rs274 (LinuxCNC's interpreter) is missing: apt-get install linuxcnc-uspace")
    pytestmark = pytest.mark.skip(reason="rs274 not installed (apt-get install linuxcnc-uspace)")

REL = 0.02  # the estimate is within 2% of the interpreter's moves (it is far closer: see the report)


def bump(n=41, size=30.0, height=5.0, x0=100.0, y0=-10.0):
    x = np.linspace(0, size, n)
    X, Y = np.meshgrid(x, x)
    Z = height * np.exp(-((X - size / 2) ** 2 + (Y - size / 2) ** 2) / (2 * (size / 6) ** 2)) - height
    V = np.stack([X.ravel() + x0, Y.ravel() + y0, Z.ravel()], 1)
    I, J = np.meshgrid(np.arange(n - 1), np.arange(n - 1))
    a = (J * n + I).ravel()
    T = np.concatenate([np.stack([a, a + 1, a + n + 1], 1), np.stack([a, a + n + 1, a + n], 1)])
    return V, T.astype(np.int32)


def circle(cx, cy, r, n=256):
    a = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    return np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)])


@pytest.fixture(scope="module")
def job():
    """Four real operations, four tools (T1 twice: a change back to it), in job order."""
    _, words = lettering.load("words")
    flat3 = Tool(name="3 mm flat", kind="FLAT", number=1, diameter=3.0, feed=900.0, plunge_feed=250.0,
                 spindle_rpm=18000.0)
    flat1 = Tool(name="1 mm flat", kind="FLAT", number=2, diameter=1.0, feed=600.0, plunge_feed=150.0,
                 spindle_rpm=20000.0)
    ball = Tool(name="3 mm ball", kind="BALL", number=3, diameter=3.0, corner_radius=1.5, feed=1500.0,
                plunge_feed=400.0, spindle_rpm=18000.0)
    vbit = Tool(name="60 deg V", kind="V", number=4, diameter=6.0, angle=60.0, feed=700.0, plunge_feed=200.0,
                spindle_rpm=16000.0)
    letters = OperationInputs(loops=words, stock_min=np.array([-5.0, -5, -10]), stock_max=np.array([80.0, 20, 0]))
    ring = OperationInputs(loops=[circle(40.0, -25.0, 12.0)], stock_min=np.array([20.0, -45, -10]),
                           stock_max=np.array([60.0, -5, 0]))
    V, T = bump()
    relief = OperationInputs(vertices=V, triangles=T, stock_min=np.array([100.0, -10, -6]),
                             stock_max=np.array([130.0, 20, 0]))
    [profile] = operations.compute("PROFILE", ring, flat3, dict(depth=3.0, stepdown=1.0, profile_side="OUTSIDE",
                                                              tolerance=0.01), name="Ring profile")
    [pocket] = operations.compute("POCKET", letters, flat1, dict(depth=0.6, stepover=0.4, tolerance=0.01),
                                name="Letter pocket")
    [raster] = operations.compute("RASTER", relief, ball, dict(stepover=1.0, sampling=0.3, tolerance=0.01,
                                                             pattern="ZIGZAG"), name="Bump finish")
    [vcarve] = operations.compute("VCARVE", letters, vbit, dict(max_depth=1.0, tolerance=0.01), name="Letter carve")
    [outline] = operations.compute("PROFILE", letters, flat3, dict(depth=1.0, profile_side="OUTSIDE", tolerance=0.01),
                                 name="Letter outline")
    tps = [profile, pocket, raster, vcarve, outline]
    for tp, name in zip(tps, ("Ring profile", "Letter pocket", "Bump finish", "Letter carve", "Letter outline")):
        tp.name, tp.safe_z = name, 5.0
        assert tp.passes, tp.name
    return tps


CASES = {
    "linuxcnc-mm-plunge": dict(post="linuxcnc", units="MM", entry="PLUNGE"),
    "linuxcnc-inch-ramp": dict(post="linuxcnc", units="INCH", entry="RAMP", program_zero=(-5.0, -45.0, 0.0),
                               spindle_dwell=2.0),
    "mach3-mm-ramp": dict(post="mach3", units="MM", entry="RAMP", ramp_height=1.0, end_position=(0.0, 40.0)),
    "grbl-mm-plunge": dict(post="grbl", units="MM", entry="PLUNGE"),
}


def settings_for(case: str) -> JobSettings:
    return JobSettings(clearance_z=15.0, rapid_rate=3000.0, tool_change_time=30.0, **CASES[case])


def interpreted(text, tps, tmp_path):
    return rs274_time.integrate(rs274_time.canonical_calls(text, tmp_path, [tp.tool.number for tp in tps]))


@pytest.mark.parametrize("case", sorted(CASES))
def test_job_estimate_matches_the_interpreted_program(job, case, tmp_path):
    settings = settings_for(case)
    text, info = build_program(job, settings)
    canon = interpreted(text, job, tmp_path)
    ours = info.machining_time
    theirs = canon.minutes(settings.rapid_rate, settings.tool_change_time)
    print(f"{case}: estimate {ours:.4f} min, rs274 {theirs:.4f} min, {100 * (ours / theirs - 1):+.4f}% "
          f"({info.line_count} lines, {canon.arc_moves} arcs)")
    assert info.tool_changes == canon.tool_changes == 4
    assert canon.arc_moves > 50  # the profile's circle and the lettering's curves are arcs
    assert ours == pytest.approx(theirs, rel=REL)
    # each part of the time on its own, so that no error hides behind another
    assert info.feed_time == pytest.approx(canon.feed_minutes, rel=REL)
    assert info.rapid_length == pytest.approx(canon.rapid_length, rel=REL)
    assert info.motion.dwell_time == pytest.approx(canon.dwell_seconds, abs=1e-9)
    # the parts add up to the whole (the end move to end_position is the job's own)
    rest = info.motion - sum((p.motion for p in info.parts), Motion())
    assert rest.feed_length == pytest.approx(0.0, abs=1e-6) and rest.tool_changes == 0
    assert (rest.rapid_length > 1.0) == (settings.end_position is not None)
    assert [p.name for p in info.parts] == [tp.name for tp in job]


@pytest.mark.parametrize("index", range(5))
def test_each_toolpath_alone_matches_the_interpreter(job, index, tmp_path):
    """What the Operations panel shows: a toolpath's estimate, from a program of it alone."""
    tp = job[index]
    settings = settings_for("linuxcnc-mm-plunge")
    text, info = build_program([tp], settings)
    (part,) = info.parts
    canon = interpreted(text, [tp], tmp_path)
    ours = part.minutes(settings.rapid_rate, settings.tool_change_time)
    theirs = canon.minutes(settings.rapid_rate, settings.tool_change_time)
    print(f"{tp.name}: estimate {ours:.4f} min, rs274 {theirs:.4f} min, {100 * (ours / theirs - 1):+.4f}%")
    assert ours == pytest.approx(theirs, rel=REL)
    assert ours == pytest.approx(info.machining_time, rel=1e-12)


@pytest.mark.parametrize("case", ["linuxcnc-mm-plunge", "mach3-mm-ramp"])
def test_toolpaths_estimated_alone_join_into_the_job(job, case):
    """What the Export panel shows before exporting: each toolpath's own estimate, joined by the
    travel from one's exit to the next one's entry and a tool change where the tool differs, is
    the job's estimate (but for the end position's move)."""
    settings = settings_for(case)
    info = build_program(job, settings)[1]
    alone = [build_program([tp], settings)[1].parts[0] for tp in job]
    joined = sum((p.motion for p in alone), Motion())
    for before, after, tp_before, tp_after in zip(alone, alone[1:], job, job[1:]):
        joined.rapid_length += travel_length(before.exit, after.entry)
        joined.tool_changes += tp_after.tool != tp_before.tool
    rest = info.motion - joined
    assert rest.feed_time == pytest.approx(0.0, abs=1e-9) and rest.tool_changes == 0
    end = 0.0 if settings.end_position is None else travel_length(
        alone[-1].exit, (*settings.end_position, settings.clearance_z))
    assert rest.rapid_length == pytest.approx(end, abs=1e-6)


def test_drawn_rapids_are_the_interpreted_traverses(job, tmp_path):
    """Every traverse rs274 sees (after the tool is placed) lies on the parts' rapid polylines,
    and the polylines are no longer than the traverses: the same moves, in world mm."""
    settings = settings_for("linuxcnc-inch-ramp")
    text, info = build_program(job, settings)
    canon = interpreted(text, job, tmp_path)
    zero = np.array(settings.program_zero)
    segments = [(a, b) for p in info.parts for line in p.rapids for a, b in zip(line[:-1], line[1:])]
    drawn = sum(float(np.linalg.norm(b - a)) for a, b in segments)
    moved = [(s + zero, e + zero) for s, e in canon.traverses if np.linalg.norm(e - s) > 1e-9]
    assert drawn == pytest.approx(sum(float(np.linalg.norm(e - s)) for s, e in moved), rel=1e-4)
    A = np.array([a for a, _ in segments])
    B = np.array([b for _, b in segments])
    # per axis half a written digit (5 decimals of an inch) and half a canonical one (rs274 prints 4)
    tol = 0.5 * 25.4 * (1e-5 + 1e-4) * math.sqrt(3)
    for s, e in moved:
        for q in (s, 0.5 * (s + e), e):
            d = B - A
            t = np.clip(np.einsum("ij,ij->i", q - A, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300), 0, 1)
            gap = np.linalg.norm(A + t[:, None] * d - q, axis=1).min()
            assert gap <= tol, f"traverse point {q} is {gap:.6f} mm from the drawn rapids"
    for p in info.parts:
        for line in p.rapids:
            assert line.shape[1] == 3 and len(line) >= 2


def test_rates_scale_their_own_parts(job):
    base = build_program(job, settings_for("linuxcnc-mm-plunge"))[1]
    slow = build_program(job, JobSettings(**{**settings_for("linuxcnc-mm-plunge").__dict__, "rapid_rate": 1500.0,
                                             "tool_change_time": 90.0}))[1]
    assert slow.feed_time == base.feed_time and slow.rapid_length == base.rapid_length
    assert slow.machining_time - base.machining_time == pytest.approx(base.rapid_length / 3000.0 + 4 * 60.0 / 60.0)
    with pytest.raises(ValueError, match="tool_change_time must not be negative"):
        build_program(job, JobSettings(tool_change_time=-1.0))


def test_motion_round_trips_and_formats():
    m = Motion(feed_length=10.0, feed_time=2.0, rapid_length=3000.0, tool_changes=2, dwell_time=6.0)
    assert Motion.from_dict(m.as_dict()) == m
    assert m.minutes(3000.0, 30.0) == pytest.approx(2.0 + 1.0 + 1.1)
    assert format_minutes(m.minutes(3000.0, 30.0)) == "4 min 06 s"
    with pytest.raises(ValueError, match="rapid rate must be positive"):
        m.minutes(0.0, 30.0)
