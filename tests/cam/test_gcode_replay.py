"""The independent G-code replay (tests/fixtures/gcode_replay.py) against brute force and
closed-form cuts, then on what our posts write."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fixtures"))
import gcode_replay as gr  # noqa: E402
import replay_surface  # noqa: E402

SHAPES = {
    "flat": gr.ToolShape("FLAT", 6.0),
    "ball": gr.ToolShape("BALL", 3.0),
    "bull": gr.ToolShape("BULL", 6.0, corner_radius=1.0),
    "v60": gr.ToolShape("V", 6.0, angle=60.0),
    "v90": gr.ToolShape("V", 10.0, angle=90.0),
    "tapered": gr.ToolShape("TAPERED", 6.35, tip_radius=0.5, taper_angle=10.0),
}


def profile(shape: gr.ToolShape, rho):
    """The profiles written out again from their definitions (not gr's code)."""
    rho = np.asarray(rho, dtype=float)
    R = shape.diameter / 2
    if shape.kind == "FLAT":
        return np.zeros_like(rho)
    if shape.kind == "BALL":
        return R - np.sqrt(R * R - rho * rho)
    if shape.kind == "BULL":
        r = shape.corner_radius
        u = np.clip(rho - (R - r), 0, None)
        return r - np.sqrt(r * r - u * u)
    if shape.kind == "V":
        return rho / math.tan(math.radians(shape.angle / 2))
    r, b = shape.tip_radius, math.radians(shape.taper_angle)
    # ball centre at height r; the cone is tangent to it where its normal is b below horizontal
    rt = r * math.cos(b)
    return np.where(rho <= rt, r - np.sqrt(np.clip(r * r - rho * rho, 0, None)),
                    r - r * math.sin(b) + (rho - rt) / math.tan(b))


def brute_envelope(shape, cx, cy, path, coarse=1001, fine=1001, with_rho=False):
    """(lowest tool surface, distance to the path) over each point, by sampling the tip path
    path(t), t in [0, 1] -> (..., 3): a coarse pass, then a fine one around each point's best sample.
    Heights are +inf where no sample comes within the radius. with_rho: also the distance from the
    axis at the lowest sample."""
    R = shape.diameter / 2
    t = np.linspace(0.0, 1.0, coarse)
    out = []
    for key in ("z", "d"):
        p = path(t)
        rho = np.hypot(cx[:, None] - p[None, :, 0], cy[:, None] - p[None, :, 1])
        score = rho if key == "d" else np.where(rho <= R, p[None, :, 2] + profile(shape, np.minimum(rho, R)), np.inf)
        k = np.argmin(score, axis=1)
        lo = t[np.maximum(k - 1, 0)]
        hi = t[np.minimum(k + 1, coarse - 1)]
        tf = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, fine)[None, :]
        q = path(tf)
        rho = np.hypot(cx[:, None] - q[..., 0], cy[:, None] - q[..., 1])
        score = rho if key == "d" else np.where(rho <= R, q[..., 2] + profile(shape, np.minimum(rho, R)), np.inf)
        out.append(score.min(axis=1))
        if key == "z":
            arg_rho = rho[np.arange(len(cx)), np.argmin(score, axis=1)]
    return (out[0], out[1], arg_rho) if with_rho else (out[0], out[1])


def segment_path(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return lambda t: a + (b - a) * np.asarray(t)[..., None]


def check_against_brute(shape, exact, cx, cy, path, tol=1e-4):
    """exact == brute force where the tool covers the point, +inf exactly where it does not."""
    R = shape.diameter / 2
    brute, dist = brute_envelope(shape, cx, cy, path)
    covered, missed = dist < R - 1e-7, dist > R + 1e-7
    assert np.isfinite(exact[covered]).all() and np.isinf(exact[missed]).all()
    ok = covered & np.isfinite(brute)
    assert ok.sum() > 0.2 * len(cx)
    assert (exact[ok] <= brute[ok] + 1e-9).all(), "below the height of a sample"
    err = np.abs(exact[ok] - brute[ok]).max()
    assert err < tol, err


RNG_SEEDS = range(6)


@pytest.mark.parametrize("name", sorted(SHAPES))
@pytest.mark.parametrize("seed", RNG_SEEDS)
def test_line_envelope_matches_dense_sampling(name, seed):
    shape = SHAPES[name]
    rng = np.random.default_rng(seed)
    a = rng.uniform(-5, 5, 3)
    b = a + rng.uniform(-6, 6, 3) * [1, 1, 0.8]
    if seed == 0:
        b[:2] = a[:2]  # vertical plunge
    if seed == 1:
        b[2] = a[2]  # horizontal
    if seed == 2:
        b[:2] = a[:2] + 1e-3  # nearly vertical
    n, R = 600, shape.diameter / 2 + 0.5
    lo, hi = np.minimum(a, b)[:2] - R, np.maximum(a, b)[:2] + R
    cx, cy = rng.uniform(lo[0], hi[0], n), rng.uniform(lo[1], hi[1], n)
    seg = np.tile(np.r_[a, b], (n, 1))
    exact = gr.line_envelope(shape, cx, cy, seg)
    check_against_brute(shape, exact, cx, cy, segment_path(a, b))
    # the closed forms agree with bisection of the derivative
    both = np.isfinite(exact)
    assert np.abs(exact[both] - gr.line_envelope(shape, cx, cy, seg, method="bisect")[both]).max() < 1e-9


@pytest.mark.parametrize("name", ["flat", "ball", "v60", "tapered"])
def test_flat_arc_envelope_matches_dense_sampling(name):
    shape = SHAPES[name]
    rng = np.random.default_rng(7)
    ox, oy, r, a0, sweep, z = 1.0, -2.0, 7.0, 0.3, -4.0, -1.5
    arc = np.tile([ox, oy, z, r, r, a0, sweep], (1500, 1))
    cx, cy = rng.uniform(-9, 11, 1500), rng.uniform(-12, 8, 1500)
    exact = gr.arc_envelope(shape, cx, cy, arc)

    def path(t):
        ang = a0 + sweep * np.asarray(t)
        return np.stack([ox + r * np.cos(ang), oy + r * np.sin(ang), np.full_like(ang, z)], axis=-1)

    check_against_brute(shape, exact, cx, cy, path)


# ------------------------------------------------------------ whole programs
STOCK = ((0.0, 0.0, -10.0), (50.0, 40.0, 0.0))


def run(body: str, tool: gr.ToolShape, cell=0.25, **kw):
    text = "G21 G90 G17 G94 G91.1\nT1 M6\nG0 Z5\nS10000 M3\n" + body + "\nG0 Z5\nM5\nM2\n"
    return gr.check_program(text, {1: tool}, *STOCK, cell=cell, **kw)


def test_single_plunge():
    rep = run("G0 X20 Y20\nG1 Z-2 F100", SHAPES["flat"])
    X, Y = rep.heightmap.centers()
    inside = np.hypot(X - 20, Y - 20) <= 3.0
    assert np.array_equal(rep.heightmap.top, np.where(inside, -2.0, 0.0))
    k = rep.plunges(0.5)
    assert len(k) == 1 and rep.line[k[0]] == 6 and rep.depth[k[0]] == pytest.approx(2.0)
    assert len(rep.plunges(2.5)) == 0 and len(rep.rapid_touches()) == 0 and len(rep.over_stepdown()) == 0


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_slot_cross_section(name):
    """A straight slot from outside the stock: every column is cut to the tool's profile."""
    shape = SHAPES[name]
    depth = 1.2
    rep = run(f"G0 X-10 Y20.05\nG1 Z{-depth} F100\nG1 X60 F500", shape, cell=0.2)
    X, Y = rep.heightmap.centers()
    R = shape.diameter / 2
    rho = np.abs(Y - 20.05)
    want = np.where(rho <= R, np.minimum(0.0, -depth + profile(shape, np.minimum(rho, R))), 0.0)
    assert np.abs(rep.heightmap.top - want).max() < 1e-9
    # its width at the top: where the profile rises above the depth (V: 2 depth tan(angle / 2))
    cut = (rep.heightmap.top < 0).any(axis=1)
    half = {"FLAT": R, "V": min(R, depth * math.tan(math.radians(shape.angle / 2)))}.get(shape.kind)
    if half is not None:
        assert np.array_equal(cut, np.abs(Y[:, 0] - 20.05) < half)
    assert rep.depth.max() == pytest.approx(-want.min()) and len(rep.plunges(0.5)) == 0
    assert len(rep.over_stepdown()) == 0
    assert len(run(f"G0 X-10 Y20.05\nG1 Z{-depth} F100\nG1 X60 F500", shape, stepdowns=1.0).over_stepdown()) == 1


def test_ball_groove_is_a_circle():
    rep = run("G0 X-5 Y10\nG1 Z-1.5 F100\nG1 X55", SHAPES["ball"], cell=0.05)
    X, Y = rep.heightmap.centers()
    col = rep.heightmap.top[:, 500]
    y = Y[:, 0]
    cut = col < 0
    # centre of the ball 1.5 - 1.5 = 0 mm below the top: the groove is a half circle of radius 1.5
    assert np.abs(col[cut] - (-np.sqrt(1.5 ** 2 - (y[cut] - 10) ** 2))).max() < 1e-9
    assert np.abs(y[cut] - 10).max() == pytest.approx(1.5, abs=0.05)


def polyline_path(pts):
    pts = np.asarray(pts, dtype=float)

    def path(t):
        u = np.asarray(t) * (len(pts) - 1)
        k = np.minimum(u.astype(int), len(pts) - 2)
        return pts[k] + (pts[k + 1] - pts[k]) * (u - k)[..., None]

    return path


def check_program_against_brute(rep, shape, path, every=1, tol=1e-4, rim=1.0):
    """The final heightmap of a one-tool program from the top of the stock equals brute force
    (within tol where the lowest sample is at most rim * radius from the axis)."""
    X, Y = rep.heightmap.centers()
    cx, cy = X.ravel()[::every], Y.ravel()[::every]
    brute, dist, rho = brute_envelope(shape, cx, cy, path, with_rho=True)
    got = rep.heightmap.top.ravel()[::every]
    R = shape.diameter / 2
    assert (got[dist > R + 1e-7] == 0).all()
    ok = np.isfinite(brute) & (dist < R - 1e-7) & (rho <= rim * R)
    assert ok.sum() > 50
    assert np.abs(got[ok] - np.minimum(brute[ok], 0)).max() < tol


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_sloped_moves_match_dense_sampling(name):
    """Ramps and 3D moves, a whole program, against dense stamping (one path: the lowest of all)."""
    shape = SHAPES[name]
    pts = [(5, 5, 2), (20, 8, -1.5), (30, 30, -0.2), (10, 25, -2.5), (10.0005, 25, -3.0)]
    body = "G0 X5 Y5\nG0 Z2\n" + "\n".join(f"G1 X{x} Y{y} Z{z} F300" for x, y, z in pts[1:])
    rep = run(body, shape, cell=0.7)
    check_program_against_brute(rep, shape, polyline_path(pts), every=3)


def test_arcs_cut_annuli():
    flat = gr.ToolShape("FLAT", 2.0)
    # a full circle of radius 10 around (25, 20) as two half circles, climb (G2) and a G3 quarter
    rep = run("G0 X35 Y20\nG1 Z-1 F100\nG2 X15 Y20 I-10 J0 F400\nX35 Y20 I10 J0", flat, cell=0.2)
    X, Y = rep.heightmap.centers()
    d = np.hypot(X - 25, Y - 20)
    assert np.array_equal(rep.heightmap.top, np.where(np.abs(d - 10) <= 1.0, -1.0, 0.0))
    q = run("G0 X35 Y20\nG1 Z-1 F100\nG3 X25 Y30 I-10 J0 F400", flat, cell=0.2)
    ang = np.arctan2(Y - 20, X - 25)
    on_arc = (np.abs(d - 10) <= 1.0) & (ang >= 0) & (ang <= math.pi / 2)
    ends = (np.hypot(X - 35, Y - 20) <= 1.0) | (np.hypot(X - 25, Y - 30) <= 1.0)
    assert np.array_equal(q.heightmap.top < 0, on_arc | ends)
    # helical: a full turn from Z0 down to Z-2 against dense stamping
    ball = SHAPES["ball"]
    h = run("G0 X35 Y20\nG1 Z0 F100\nG2 X35 Y20 Z-2 I-10 J0 F400", ball, cell=0.4)

    def helix(t):
        t = np.asarray(t)
        ang = -2 * math.pi * t
        return np.stack([25 + 10 * np.cos(ang), 20 + 10 * np.sin(ang), -2 * t], axis=-1)

    # chords within arc_sag = 0.002 mm of the arc: heights within 0.002 h'(rho), h'(0.8 R) = 4/3
    check_program_against_brute(h, ball, helix, every=2, tol=3e-3, rim=0.8)


def test_arc_radius_mismatch_is_refused():
    with pytest.raises(ValueError, match="line 7: arc start radius"):
        run("G0 X35 Y20\nG1 Z-1 F100\nG2 X15 Y20 I-10.2 J0", gr.ToolShape("FLAT", 2.0))


def test_inches_equal_millimetres():
    mm = run("G0 X25.4 Y12.7\nG1 Z-1.27 F100\nG2 X12.7 Y25.4 I-12.7 J0\nG1 X2.54 Z-0.635", SHAPES["v60"])
    inch = gr.check_program("G20 G90 G17 G94 G91.1\nT1 M6\nG0 Z0.2\nS10000 M3\nG0 X1 Y0.5\nG1 Z-0.05 F4\n"
                            "G2 X0.5 Y1 I-0.5 J0\nG1 X0.1 Z-0.025\nG0 Z0.2\nM2\n", {1: SHAPES["v60"]}, *STOCK, cell=0.25)
    assert np.abs(mm.heightmap.top - inch.heightmap.top).max() < 1e-9
    assert inch.feed[1] == pytest.approx(101.6)


def test_rapid_through_material_is_reported_and_cut():
    rep = run("G0 X-5 Y20\nG0 Z-0.5\nG0 X55\nG1 Z-1 F100", SHAPES["flat"])
    touch = rep.rapid_touches()
    assert list(rep.line[touch]) == [7] and rep.depth[touch[0]] == pytest.approx(0.5)
    assert rep.heightmap.top.min() == pytest.approx(-0.5)  # the G1 Z-1 is outside the stock
    assert "rapids touching: 1" in rep.summary()


@pytest.mark.parametrize("line, match", [
    ("G91", "G91 is not supported"), ("G18", "G18 is not supported"), ("G92 X0", "G92 is not supported"),
    ("G2 X1 Y1 R5", "word R5"), ("G1 A5", "word A5"), ("G55", "G55"), ("G1 X1 X2", "word X appears twice"),
    ("(unclosed", "unclosed comment"), ("G1 X1 F100 #1", "cannot read"),
])
def test_unsupported_words_are_refused(line, match):
    with pytest.raises(ValueError, match=match):
        run(line, SHAPES["flat"])


def test_program_zero_from_the_header():
    text = ("(Intaglio job)\n(program zero at world X10 Y-5 Z2 mm)\nG21 G90\nT1 M6\nG0 Z5\nS1 M3\n"
            "G0 X0 Y20\nG1 Z-3 F100\nG0 Z5\nM2\n")
    rep = gr.check_program(text, {1: SHAPES["flat"]}, *STOCK, cell=0.5)
    assert rep.program_zero == (10.0, -5.0, 2.0)
    X, Y = rep.heightmap.centers()
    assert np.array_equal(rep.heightmap.top, np.where(np.hypot(X - 10, Y - 15) <= 3, -1.0, 0.0))
    other = gr.check_program(text, {1: SHAPES["flat"]}, *STOCK, cell=0.5, program_zero=(0, 0, 0))
    assert other.heightmap.top.min() == -3.0


def test_operations_and_stepdowns_by_name_and_tool():
    text = ("G21 G90\nT1 M6\nG0 Z5\nS1 M3\n(toolpath 'Rough' [ROUGH])\nG0 X-5 Y10\nG1 Z-2 F100\nG1 X55 F500\n"
            "G0 Z5\n(toolpath 'Finish [fine]' [RASTER])\nG0 X-5 Y20\nG1 Z-3 F100\nG1 X55\nG0 Z5\n"
            "(toolpath 'x' is empty: skipped)\nG0 X-5 Y30\nG1 Z-1\nG1 X55\nM2\n")
    tools = {1: SHAPES["flat"]}
    rep = gr.check_program(text, tools, *STOCK, cell=0.5, stepdowns={"Rough": 2.5, 1: 1.0})
    assert rep.operations == [("Rough", "ROUGH"), ("Finish [fine]", "RASTER")]
    assert [rep.op_name(k) for k in rep.over_stepdown()] == ["Finish [fine]"]
    assert rep.limit[rep.line == 8][0] == 2.5 and rep.limit[rep.line == 13][0] == 1.0
    assert rep.op[-1] == 1  # moves after the skipped comment stay with the last toolpath
    assert len(gr.check_program(text, tools, *STOCK, cell=0.5).over_stepdown()) == 0  # default: diameter
    assert len(gr.check_program(text, tools, *STOCK, cell=0.5, stepdowns=1.5).over_stepdown()) == 2


def test_grbl_tool_change_comments_and_pauses():
    text = ("G21 G90 G17 G94 G91.1\nG40 G49\n(load T1 FLAT D6 mm 'a')\nS1 M3\nG0 Z5\nG0 X10 Y10\nG1 Z-1 F100\n"
            "G0 Z10\nM5\n(tool change: load T2 BALL D3 mm 'b')\n(zero Z on the new tool, then cycle start)\nM0\n"
            "S1 M3\nG0 Z10\nG0 X30 Y10\nG1 Z-1 F100\nG0 Z10\nM5\nM2\n")
    rep = gr.check_program(text, {1: SHAPES["flat"], 2: SHAPES["ball"]}, *STOCK, cell=0.1)
    X, Y = rep.heightmap.centers()
    assert list(np.unique(rep.tool)) == [1, 2]
    assert ((rep.heightmap.top < 0) == ((np.hypot(X - 10, Y - 10) <= 3) | (np.hypot(X - 30, Y - 10) < math.sqrt(1.5 ** 2 - 0.5 ** 2)))).all()
    # after the pause the position is unknown: a cut before writing every axis is refused
    with pytest.raises(ValueError, match="line 14: a move from an unknown position"):
        gr.check_program(text.replace("S1 M3\nG0 Z10\nG0 X30", "S1 M3\nG1 Z-1\nG0 X30"),
                         {1: SHAPES["flat"], 2: SHAPES["ball"]}, *STOCK)
    with pytest.raises(ValueError, match="tool T2 is not in the tool table"):
        gr.check_program(text, {1: SHAPES["flat"]}, *STOCK)


def test_spindle_off_and_missing_tool():
    rep = gr.check_program("G21 G90\nT1 M6\nG0 Z5\nG0 X10 Y10\nG1 Z-1 F100\nM2\n", {1: SHAPES["flat"]}, *STOCK)
    assert len(rep.spindle_off_cuts()) == 1
    with pytest.raises(ValueError, match="line 3: the move goes below the stock top but no tool is loaded"):
        gr.check_program("G21 G90\nG0 X0 Y0 Z5\nG1 Z-1 F100\nM2\n", {1: SHAPES["flat"]}, *STOCK)
    with pytest.raises(ValueError, match="feed move without a feed rate"):
        gr.check_program("G21 G90\nT1 M6\nG0 Z5\nG0 X0 Y0\nG1 Z-1\nM2\n", {1: SHAPES["flat"]}, *STOCK)


def test_cut_through_stops_at_the_stock_bottom():
    rep = run("G0 X20 Y20\nG1 Z-15 F100", SHAPES["flat"])
    assert rep.heightmap.top.min() == -10.0 and rep.depth[rep.line == 6][0] == pytest.approx(10.0)


def test_model_heights_and_surface_comparison():
    hm = gr.Heightmap.of_stock(*STOCK, 0.5)
    V = np.array([[5, 5, -1], [45, 5, -3], [45, 35, -2], [5, 35, 0]], dtype=float)
    T = np.array([[0, 1, 2], [0, 2, 3]])
    model = replay_surface.model_heights(V, T, hm)
    X, Y = hm.centers()
    inside = (X >= 5) & (X <= 45) & (Y >= 5) & (Y <= 35)
    assert np.array_equal(np.isfinite(model), inside)
    # the plane z = -1 - (x - 5) / 20 + (y - 5) / 30 on the first triangle (below the diagonal)
    lower = inside & ((Y - 5) * 40 <= (X - 5) * 30)
    assert np.abs(model[lower] - (-1 - (X[lower] - 5) / 20 + (Y[lower] - 5) / 30)).max() < 1e-9
    hm.top[:] = np.where(inside, model, 0.0)
    cmp = replay_surface.compare_surface(hm, model)
    assert cmp.within == 1.0 and cmp.gouges == 0 and cmp.cells == inside.sum()
    hm.top[lower] -= 0.05
    cmp = replay_surface.compare_surface(hm, model, tolerance=0.1, gouge_tolerance=0.01)
    assert cmp.within == 1.0 and cmp.gouges == lower.sum() and cmp.max_gouge == pytest.approx(0.05)
    hm.top[lower] += 0.3
    cmp = replay_surface.compare_surface(hm, model)
    assert cmp.within == pytest.approx(1 - lower.sum() / inside.sum()) and cmp.max_left == pytest.approx(0.25)


# ------------------------------------------------------------ our posts' programs
def _small_job_report(post, units="MM", entry="PLUNGE", arcs=True, zero=(0.0, 0.0, 0.0)):
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import test_gcode

    from cam.gcode import JobSettings, build_program

    job = test_gcode.small_job()
    text = build_program(job, JobSettings(post=post, units=units, entry=entry, use_arcs=arcs, program_zero=zero,
                                          ramp_angle=3.0))[0]
    tools = {tp.tool.number: tp.tool for tp in job}  # cam.tools.Tool read by its attribute names
    return gr.check_program(text, tools, (-5.0, -5.0, -3.0), (25.0, 20.0, 0.0), cell=0.2)


def test_every_post_and_unit_cuts_the_same_stock():
    base = _small_job_report("linuxcnc")
    assert [name for name, _ in base.operations] == ["circle", "rows"]
    assert set(base.tool[base.op == 0]) == {1} and set(base.tool[base.op == 1]) == {2}
    assert (base.heightmap.top < -0.9).sum() > 500
    for post, units, arcs, zero in (("grbl", "MM", True, (0, 0, 0)), ("mach3", "MM", True, (0, 0, 0)),
                                    ("linuxcnc", "INCH", True, (3.0, -2.0, 0.5)), ("grbl", "INCH", True, (0, 0, 0)),
                                    ("linuxcnc", "MM", False, (0, 0, 0))):
        rep = _small_job_report(post, units, arcs=arcs, zero=zero)
        assert rep.program_zero == tuple(float(v) for v in zero)
        # 4 decimals in mm, 5 in inches; arc fitting within 0.005 mm (the profiles' slopes below 3 there)
        tol = 2e-3 if arcs else 0.02
        assert np.abs(rep.heightmap.top - base.heightmap.top).max() < tol, (post, units, arcs)


def test_plunge_entry_is_flagged_and_ramps_are_not():
    plunge = _small_job_report("linuxcnc", entry="PLUNGE")
    deep = plunge.plunges(0.5)
    assert len(deep) >= 1 and plunge.op_name(deep[0]) == "circle" and plunge.depth[deep[0]] == pytest.approx(1.0)
    ramp = _small_job_report("grbl", entry="RAMP")
    assert len(ramp.plunges(0.5)) == 0 and len(ramp.rapid_touches()) == 0
    # the ramps reach the same depth: the circle's stock is the same
    assert np.abs(ramp.heightmap.top - plunge.heightmap.top).max() < 2e-3


def test_moves_below_the_stock_bottom_are_reported():
    # the heightmap stops at the bottom, so such a move's depth cannot show it
    text = "G21 G90\nT1 M6\nG0 X1 Y1 Z5\nG1 Z-3 F100\nG1 X4\nG0 Z5\nM2\n"
    report = gr.check_program(text, {1: gr.ToolShape("FLAT", 2.0)}, (0, 0, -2), (10, 10, 0), cell=0.5,
                              default_stepdown=10.0)
    assert list(report.below_stock()) == [0, 1, 2]  # the plunge, the cut and the retract from it
    assert "below the stock's bottom: 3" in report.summary()
