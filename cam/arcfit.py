"""Arc fitting: turn a dense polyline into a few long lines and G2/G3 arcs.

`fit_polyline(points, tolerance)` walks the polyline greedily. From the
current vertex it finds the longest run of following vertices that one
straight line can replace, and the longest run that one circular arc in the
XY plane can replace (at constant Z, or helical: Z linear in the swept
angle). It keeps whichever covers more vertices and goes on from its end.
Every element starts and ends on an original vertex, so the fitted path is
continuous and never drifts.

A run is accepted only if the element stays within `tolerance` of the
original polyline both ways:

* line: every skipped vertex lies within tolerance of the chord segment (3D)
  and the vertices advance along it (no doubling back by more than the
  tolerance);
* arc: the vertices advance monotonically around the centre in one
  direction (each segment subtends less than half a turn, the whole arc at
  most `max_sweep`), every vertex is within tolerance of the arc (radial and
  Z error combined at its angle), and so is every segment's closest
  approach to the centre and its midpoint (where a chord sags the most).

With both conditions the arc lies within tolerance of the polyline too: the
arc point at any angle is within tolerance of the polyline point at the same
angle. Arcs are fitted by least squares with the centre constrained to the
perpendicular bisector of the chord (an exact linear solve refined by two
Gauss-Newton steps on the geometric distance, vertices and segment midpoints
both counted), so a polygon cut from a circle at its sagitta is fitted to
the middle of its band rather than to its corners.

Everything here is in millimetres and in the frame of the input points.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

DEFAULT_MAX_SWEEP = math.radians(350.0)
_TINY = 1e-12


@dataclass(frozen=True)
class FittedPath:
    """A polyline replaced by lines and arcs.

    points: the input vertices after removing consecutive duplicates (N, 3).
    Element k runs from points[ends[k-1]] (points[0] for k = 0) to
    points[ends[k]]. For an arc, centers[k] is its XY centre, ccw[k] its
    direction seen from +Z (True: G3) and sweeps[k] the swept angle in
    radians; Z changes linearly with the angle (helix). Lines have NaN
    centres and zero sweep.
    """

    points: np.ndarray
    ends: np.ndarray
    is_arc: np.ndarray
    centers: np.ndarray
    ccw: np.ndarray
    sweeps: np.ndarray

    @property
    def element_count(self) -> int:
        return len(self.ends)

    @property
    def arc_count(self) -> int:
        return int(self.is_arc.sum())

    def starts(self) -> np.ndarray:
        """Start vertex index of every element."""
        return np.concatenate([[0], self.ends[:-1]]).astype(np.int64) if len(self.ends) else np.zeros(0, np.int64)

    def sample(self, max_step: float = 0.05) -> np.ndarray:
        """The fitted path as a dense (K, 3) polyline: arcs sampled so that
        consecutive samples are at most max_step mm apart along the arc."""
        if max_step <= 0:
            raise ValueError(f"max_step must be positive, got {max_step}")
        out = [self.points[:1]]
        for k, (s, e) in enumerate(zip(self.starts(), self.ends)):
            p0, p1 = self.points[s], self.points[e]
            if not self.is_arc[k]:
                out.append(p1[None])
                continue
            c = self.centers[k]
            r = float(np.hypot(*(p0[:2] - c)))
            sweep = float(self.sweeps[k])
            n = max(2, int(math.ceil(sweep * r / max_step)) + 1)
            a0 = math.atan2(p0[1] - c[1], p0[0] - c[0])
            sign = 1.0 if self.ccw[k] else -1.0
            f = np.linspace(0.0, 1.0, n)[1:]
            ang = a0 + sign * sweep * f
            seg = np.column_stack([c[0] + r * np.cos(ang), c[1] + r * np.sin(ang), p0[2] + (p1[2] - p0[2]) * f])
            seg[-1] = p1
            out.append(seg)
        return np.concatenate(out)


def dedupe(points: np.ndarray, eps: float = 1e-7) -> np.ndarray:
    """Drop vertices closer than eps to the previous kept vertex (keeps the
    last vertex, so closed loops stay closed)."""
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


def _line_ok(P: np.ndarray, i: int, j: int, tol: float) -> bool:
    if j == i + 1:
        return True
    a = P[i]
    d = P[j] - a
    l2 = float(d @ d)
    if l2 < _TINY:
        return False
    q = P[i + 1 : j] - a
    t = (q @ d) / l2
    tc = np.minimum(np.maximum(t, 0.0), 1.0)  # to the segment, not the infinite line
    off = q - tc[:, None] * d
    if float(np.max(np.einsum("ij,ij->i", off, off))) > tol * tol:
        return False
    # the vertices advance along the chord (doubling back by at most tol)
    slack = tol / math.sqrt(l2)
    if t[0] < -slack or t[-1] > 1.0 + slack:
        return False
    return len(t) < 2 or bool(np.min(t[1:] - t[:-1]) >= -slack)


def _arc_fit(P, i, j, tol, helical, min_r, max_r, max_sweep):
    """The arc through P[i] and P[j] replacing P[i..j], or None."""
    pts = P[i : j + 1]
    z0 = float(pts[0, 2])
    z1 = float(pts[-1, 2])
    if not helical and abs(z1 - z0) > 1e-9:
        return None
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
    # fit set: interior vertices and all segment midpoints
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
    r = math.hypot(h, t)
    if not (min_r <= r <= max_r):
        return None
    c = mid + t * nrm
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
    # vertices
    rho = np.sqrt(np.einsum("ij,ij->i", rel, rel))
    zarc = z0 + dz * (phi / sweep)
    if float(((rho - r) ** 2 + (pts[:, 2] - zarc) ** 2).max()) > tol2:
        return None
    # segment interiors: closest approach to the centre, and the midpoint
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


def _gallop(ok, lo: int, hi: int, guess: int = 1) -> int:
    """Largest j in [lo, hi] reached by doubling then bisection, given ok(lo)
    is True, first trying lo + guess - 1 (the length of the previous run).
    The predicate need not be monotone; the result satisfies ok."""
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


def fit_polyline(
    points: np.ndarray,
    tolerance: float,
    *,
    arcs: bool = True,
    helical: bool = True,
    merge_lines: bool = True,
    min_radius: float = 0.05,
    max_radius: float = 5000.0,
    max_sweep: float = DEFAULT_MAX_SWEEP,
) -> FittedPath:
    """Replace the (N, 3) polyline `points` by lines and XY arcs within
    `tolerance` mm (see the module doc). arcs=False only merges collinear
    runs; merge_lines=False keeps every original segment that no arc covers;
    helical=False allows arcs only at constant Z."""
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"fit_polyline needs (N, 3) points, got shape {pts.shape}")
    if not np.isfinite(pts).all():
        bad = int(np.flatnonzero(~np.isfinite(pts).all(axis=1))[0])
        raise ValueError(f"polyline point {bad} is not finite")
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise ValueError(f"arc fitting tolerance must be a positive number of mm, got {tolerance}")
    if not (0 < min_radius <= max_radius):
        raise ValueError(f"arc radius limits must satisfy 0 < min_radius <= max_radius, got {min_radius}, {max_radius}")
    if not (0 < max_sweep < 2 * math.pi):
        raise ValueError(f"max_sweep must be between 0 and 2*pi radians, got {max_sweep}")
    P = dedupe(pts)
    n = len(P)
    ends: list[int] = []
    is_arc: list[bool] = []
    centers: list[tuple[float, float]] = []
    ccw: list[bool] = []
    sweeps: list[float] = []
    nan2 = (math.nan, math.nan)
    i = 0
    guess = 1  # vertices covered by the previous element
    while i < n - 1:
        if merge_lines:
            j_line = _gallop(lambda j: _line_ok(P, i, j, tolerance), i + 1, n - 1, guess)
        else:
            j_line = i + 1
        best = None
        if arcs and j_line < n - 1:
            lo = max(i + 2, j_line + 1)
            cache: dict[int, object] = {}

            def arc_ok(j: int) -> bool:
                if j not in cache:
                    cache[j] = _arc_fit(P, i, j, tolerance, helical, min_radius, max_radius, max_sweep)
                return cache[j] is not None

            if lo <= n - 1 and arc_ok(lo):
                j_arc = _gallop(arc_ok, lo, n - 1, max(1, guess - (lo - i) + 1))
                best = (j_arc, cache[j_arc])
        if best is not None:
            j, (c, is_ccw, sweep) = best
            ends.append(j)
            is_arc.append(True)
            centers.append(c)
            ccw.append(is_ccw)
            sweeps.append(sweep)
            guess = j - i
            i = j
        else:
            ends.append(j_line)
            is_arc.append(False)
            centers.append(nan2)
            ccw.append(False)
            sweeps.append(0.0)
            guess = j_line - i
            i = j_line
    return FittedPath(
        points=P,
        ends=np.asarray(ends, dtype=np.int64),
        is_arc=np.asarray(is_arc, dtype=bool),
        centers=np.asarray(centers, dtype=np.float64).reshape(-1, 2),
        ccw=np.asarray(ccw, dtype=bool),
        sweeps=np.asarray(sweeps, dtype=np.float64),
    )
