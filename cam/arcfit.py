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

The walk and its tests run in the engine (intaglio_native.fit_polyline;
the contract and numerical limits are in native/src/toolpath/arcfit.hpp);
this module holds the fitted path type the G-code writer reads.

Everything here is in millimetres and in the frame of the input points.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import intaglio_native as ig
import numpy as np

DEFAULT_MAX_SWEEP = math.radians(350.0)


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
    return ig.dedupe_polyline(np.asarray(points, dtype=np.float64), eps)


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
    helical=False allows arcs only at constant Z. ValueError names bad input."""
    P, ends, is_arc, centers, ccw, sweeps = ig.fit_polyline(
        np.asarray(points, dtype=np.float64), float(tolerance), arcs=bool(arcs), helical=bool(helical),
        merge_lines=bool(merge_lines), min_radius=float(min_radius), max_radius=float(max_radius),
        max_sweep=float(max_sweep))
    return FittedPath(points=P, ends=ends, is_arc=is_arc, centers=centers, ccw=ccw, sweeps=sweeps)
