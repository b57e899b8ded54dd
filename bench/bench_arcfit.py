"""Arc fitting benchmark: the engine's fitter (intaglio_native.fit_polyline via
cam.arcfit) against the numpy fitter it replaced (BASELINE below), in the
same run. Prints seconds, points per second and the ratio engine / baseline.

Inputs:
  (a) relief: the demo job's relief passes (examples/demo.py relief_arrays,
      100 x 80 x 8 mm): 3D roughing with a 6 mm flat end mill, the 3 mm
      ball-nose raster finish at 0.3 mm sampling and the tapered ball's rest
      finish at 0.25 mm, with the demo's settings;
  (b) circles: pocket-like concentric circles (radius 1..40 mm, sampled at
      a sagitta of tol / 2) and helical ramps (radius 3 mm, 0.5 mm pitch).
Each with arcs on (lines and arcs) and off (lines merged only), at the
G-code writer's default fitting tolerance (0.004 mm).

The baseline is slow (minutes on the whole relief): it runs on the first
--baseline-points points of each input (whole passes) and is compared per
point. The engine runs on everything.

Run: PYTHONPATH=build/pyengine:build/pkgroot python bench/bench_arcfit.py [--baseline-points 30000]
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "examples"))

from demo import relief_arrays  # noqa: E402

from intaglio.cam import operations  # noqa: E402
from intaglio.cam.arcfit import fit_polyline  # noqa: E402
from intaglio.cam.operations import OperationInputs  # noqa: E402
from intaglio.cam.tools import Tool  # noqa: E402

TOL = 0.004  # gcode.JobSettings' arc_tolerance 0.005 less two output quanta (mm, 3 decimals)
FLAT6 = Tool(name="Flat 6 mm", kind="FLAT", number=1, diameter=6.0, feed=1500.0, plunge_feed=400.0)
BALL3 = Tool(name="Ball 3 mm", kind="BALL", number=2, diameter=3.0, corner_radius=1.5, feed=1200.0)
FINISH = dict(stepover=0.6, sampling=0.3, tolerance=0.01)
ROUGH = dict(stepdown=2.0, stepover=2.4, stock_to_leave=0.5, sampling=0.5, tolerance=0.01)
TAPERED = Tool(name="Tapered 0.5 mm", kind="TAPERED", number=3, diameter=3.175, tip_radius=0.25, taper_angle=5.0,
               feed=900.0, plunge_feed=250.0)
REST = dict(stepover=0.3, sampling=0.25, rest_threshold=0.1, tolerance=0.01)


# ==== BASELINE: the numpy fitter of cam/arcfit.py before the engine port ====
# Kept here ONLY as the benchmark's baseline (not used anywhere else).
_TINY = 1e-12


def _baseline_dedupe(points, eps=1e-7):
    pts = np.asarray(points, dtype=np.float64)
    if len(pts) < 2:
        return pts.copy()
    keep = [0]
    last = pts[0]
    d = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    if (d > eps).all():
        return pts.copy()
    for k in range(1, len(pts)):
        if np.linalg.norm(pts[k] - last) > eps:
            keep.append(k)
            last = pts[k]
    if keep[-1] != len(pts) - 1:
        if len(keep) > 1:
            keep[-1] = len(pts) - 1
        else:
            keep.append(len(pts) - 1)
    out = pts[keep]
    if len(out) == 2 and np.linalg.norm(out[1] - out[0]) <= eps:
        return out[:1].copy()
    return out


def _baseline_line_ok(P, i, j, tol):
    if j == i + 1:
        return True
    a = P[i]
    d = P[j] - a
    l2 = float(d @ d)
    if l2 < _TINY:
        return False
    q = P[i + 1 : j] - a
    t = (q @ d) / l2
    tc = np.minimum(np.maximum(t, 0.0), 1.0)
    off = q - tc[:, None] * d
    if float(np.max(np.einsum("ij,ij->i", off, off))) > tol * tol:
        return False
    slack = tol / math.sqrt(l2)
    if t[0] < -slack or t[-1] > 1.0 + slack:
        return False
    return len(t) < 2 or bool(np.min(t[1:] - t[:-1]) >= -slack)


def _baseline_arc_centre(pts):
    """(c, r, mid-chord frame) of the bisector-constrained fit, or None."""
    a = pts[0, :2]
    b = pts[-1, :2]
    chord = b - a
    length = math.hypot(chord[0], chord[1])
    if length < 1e-6:
        return None
    u = chord / length
    nrm = np.array([-u[1], u[0]])
    mid = 0.5 * (a + b)
    h = 0.5 * length
    xy = pts[:, :2]
    q = np.concatenate([xy[1:-1], 0.5 * (xy[:-1] + xy[1:])]) - mid
    qn = q @ nrm
    bb = 4.0 * float(qn @ qn)
    if bb <= _TINY:
        return None
    qa = np.einsum("ij,ij->i", q, q) - h * h
    t = float(2.0 * (qa @ qn) / bb)
    for _ in range(2):
        r = math.hypot(h, t)
        d = q - t * nrm
        rho = np.sqrt(np.einsum("ij,ij->i", d, d))
        if (rho < _TINY).any():
            return None
        f = rho - r
        df = -(d @ nrm) / rho - t / r
        den = float(df @ df)
        if den <= _TINY:
            break
        t -= float(f @ df) / den
    return mid + t * nrm, math.hypot(h, t)


def _baseline_arc_fit(P, i, j, tol, helical, min_r, max_r, max_sweep):
    pts = P[i : j + 1]
    z0 = float(pts[0, 2])
    z1 = float(pts[-1, 2])
    if not helical and abs(z1 - z0) > 1e-9:
        return None
    fit = _baseline_arc_centre(pts)
    if fit is None:
        return None
    c, r = fit
    if not (min_r <= r <= max_r):
        return None
    xy = pts[:, :2]
    rel = xy - c
    cross = rel[:-1, 0] * rel[1:, 1] - rel[:-1, 1] * rel[1:, 0]
    dot = np.einsum("ij,ij->i", rel[:-1], rel[1:])
    steps = np.arctan2(cross, dot)
    sign = 1.0 if steps.sum() > 0 else -1.0
    ss = steps * sign
    if (ss <= 1e-12).any() or (ss >= math.pi - 1e-9).any():
        return None
    phi = np.concatenate([[0.0], np.cumsum(ss)])
    sweep = float(phi[-1])
    if sweep > max_sweep:
        return None
    dz = z1 - z0
    tol2 = tol * tol
    rho = np.sqrt(np.einsum("ij,ij->i", rel, rel))
    zarc = z0 + dz * (phi / sweep)
    if float(((rho - r) ** 2 + (pts[:, 2] - zarc) ** 2).max()) > tol2:
        return None
    p0 = rel[:-1]
    e = rel[1:] - p0
    ee = np.einsum("ij,ij->i", e, e)
    za = pts[:-1, 2]
    zb = pts[1:, 2]
    tau_foot = np.clip(-np.einsum("ij,ij->i", p0, e) / np.maximum(ee, _TINY), 0.0, 1.0)
    for tau in (tau_foot, np.full_like(ee, 0.5)):
        fpt = p0 + tau[:, None] * e
        rf = np.sqrt(np.einsum("ij,ij->i", fpt, fpt))
        cf = p0[:, 0] * fpt[:, 1] - p0[:, 1] * fpt[:, 0]
        dfp = np.einsum("ij,ij->i", p0, fpt)
        phif = phi[:-1] + sign * np.arctan2(cf, dfp)
        zf = za + tau * (zb - za)
        zarcf = z0 + dz * (phif / sweep)
        if float(((rf - r) ** 2 + (zf - zarcf) ** 2).max()) > tol2:
            return None
    return (float(c[0]), float(c[1])), sign > 0, sweep


def _baseline_gallop(ok, lo, hi, guess=1):
    good = lo
    step = 1
    bad = None
    first = min(lo + guess - 1, hi)
    if first > lo:
        if ok(first):
            good = first
            step = max(1, guess)
        else:
            bad = first
    while bad is None and good < hi:
        cand = min(good + step, hi)
        if ok(cand):
            good = cand
            step *= 2
        else:
            bad = cand
            break
    if bad is None:
        return good
    while bad - good > 1:
        m = (good + bad) // 2
        if ok(m):
            good = m
        else:
            bad = m
    return good


def baseline_fit_polyline(points, tolerance, *, arcs=True, helical=True, merge_lines=True, min_radius=0.05,
                          max_radius=5000.0, max_sweep=math.radians(350.0)):
    """The old fitter's walk; returns (ends, is_arc) only (what the bench compares)."""
    P = _baseline_dedupe(points)
    n = len(P)
    ends, is_arc = [], []
    i = 0
    guess = 1
    while i < n - 1:
        if merge_lines:
            j_line = _baseline_gallop(lambda j: _baseline_line_ok(P, i, j, tolerance), i + 1, n - 1, guess)
        else:
            j_line = i + 1
        j_best = None
        if arcs and j_line < n - 1:
            lo = max(i + 2, j_line + 1)
            cache = {}

            def arc_ok(j):
                if j not in cache:
                    cache[j] = _baseline_arc_fit(P, i, j, tolerance, helical, min_radius, max_radius, max_sweep)
                return cache[j] is not None

            if lo <= n - 1 and arc_ok(lo):
                j_best = _baseline_gallop(arc_ok, lo, n - 1, max(1, guess - (lo - i) + 1))
        j = j_line if j_best is None else j_best
        ends.append(j)
        is_arc.append(j_best is not None)
        guess = j - i
        i = j
    return np.asarray(ends, dtype=np.int64), np.asarray(is_arc, dtype=bool)
# ==== end of BASELINE ====


def relief_passes():
    V, T = relief_arrays()
    box = [np.array([-3.0, -3.0]), np.array([103.0, -3.0]), np.array([103.0, 83.0]), np.array([-3.0, 83.0])]

    def inputs(previous=()):
        return OperationInputs(vertices=V, triangles=T, boundary=[np.array(box)],
                               stock_min=np.array([-6.0, -6.0, -12.0]), stock_max=np.array([106.0, 86.0, 0.0]),
                               previous_toolpaths=list(previous))

    [rough] = operations.compute("ROUGHING", inputs(), FLAT6, dict(ROUGH))
    [finish] = operations.compute("RASTER", inputs([rough]), BALL3, dict(FINISH))
    [rest] = operations.compute("REST", inputs([rough, finish]), TAPERED, dict(REST))
    return [p.points for tp in (rough, finish, rest) for p in tp.passes]


def circle_passes():
    out = []
    for r in np.arange(1.0, 40.0, 0.8):  # pocket rings, one full turn each
        n = int(math.ceil(2 * math.pi / (2 * math.acos(1 - 0.5 * TOL / r)))) + 1
        a = np.linspace(0.0, 2 * math.pi, n)
        out.append(np.column_stack([r * np.cos(a), r * np.sin(a), np.full(n, -2.0)]))
    for k in range(20):  # helical ramps: 4 turns down at 0.5 mm a turn
        r = 3.0
        n = int(math.ceil(8 * math.pi / (2 * math.acos(1 - 0.5 * TOL / r)))) + 1
        a = np.linspace(0.0, 8 * math.pi, n)
        out.append(np.column_stack([10 * k + r * np.cos(a), r * np.sin(a), -0.5 * a / (2 * math.pi)]))
    return out


def first_points(passes, limit):
    taken, count = [], 0
    for p in passes:
        if count >= limit:
            break
        taken.append(p)
        count += len(p)
    return taken, count


def run(label, passes, baseline_points):
    total = sum(len(p) for p in passes)
    sub, sub_count = first_points(passes, baseline_points)
    for arcs in (True, False):
        t = time.perf_counter()
        fits = [fit_polyline(p, TOL, arcs=arcs) for p in passes]
        t_new = time.perf_counter() - t
        elements = sum(f.element_count for f in fits)
        arcs_n = sum(f.arc_count for f in fits)
        t = time.perf_counter()
        old = [baseline_fit_polyline(p, TOL, arcs=arcs) for p in sub]
        t_old = time.perf_counter() - t
        same = all(np.array_equal(o[0], f.ends) and np.array_equal(o[1], f.is_arc) for o, f in zip(old, fits))
        new_rate, old_rate = total / t_new, sub_count / t_old
        print(f"{label:<9}{'on' if arcs else 'off':>5}{total:>9}{t_new:>9.3f}{new_rate:>13.3g}"
              f"{sub_count:>9}{t_old:>9.2f}{old_rate:>13.3g}{new_rate / old_rate:>8.0f}"
              f"{elements:>9}{arcs_n:>8}  {'same' if same else 'DIFFERENT'}")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--baseline-points", type=int, default=30000,
                        help="points of each input the (slow) baseline fits")
    args = parser.parse_args()
    t = time.perf_counter()
    relief = relief_passes()
    print(f"relief passes computed in {time.perf_counter() - t:.1f} s; tolerance {TOL} mm")
    print(f"{'input':<9}{'arcs':>5}{'points':>9}{'engine s':>9}{'engine pt/s':>13}"
          f"{'base pts':>9}{'base s':>9}{'base pt/s':>13}{'ratio':>8}{'elements':>9}{'arcs':>8}  ends")
    run("relief", relief, args.baseline_points)
    run("circles", circle_passes(), args.baseline_points)


if __name__ == "__main__":
    main()
