"""Pencil finishing (cam.pencil) against closed forms.

A valley of two planes has one crease, and a ball (or a tapered ball's tip ball) of radius rho
touches both planes exactly when its centre is rho from each: the centres form a straight line
(the intersection of the two planes offset by rho), whose projection is where a pencil pass
must run and whose height minus rho is its tip height. The tests build such valleys as exact
meshes (the crease is a mesh edge) at drawn angles, positions and slopes, and check every pass
point against that line; a ridge (convex edge) and a smooth bowl must give no pass; a conical
ring valley gives one closed pass along its whole length, sitting in a valley of the tool's tip
surface at every point (an independent check: drop-cutter on both sides across the pass).
Layering against the stock and bad input at the operation level: tests/cam/test_layers.py.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import intaglio_native as ig
from intaglio.cam.pencil import default_spacing, pencil_finish
from intaglio.cam.tools import Tool

BALL1 = Tool(name="Ball 1", kind="BALL", diameter=1.0, flute_length=20.0)
TAPERED = Tool(name="Tapered", kind="TAPERED", diameter=3.175, tip_radius=0.25, taper_angle=5.0, flute_length=20.0)
W = 10.0  # the model is the square [0, W]^2


def _fan(poly: np.ndarray, z_of) -> tuple[np.ndarray, np.ndarray]:
    v = np.column_stack([poly, z_of(poly)])
    n = len(poly)
    return v, np.array([[0, k, k + 1] for k in range(1, n - 1)], np.int32)


def _split_square(p: np.ndarray, m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The square cut by the line through p with normal m: the (convex) parts with u < 0 and u > 0."""
    sq = np.array([[0, 0], [W, 0], [W, W], [0, W]], float)
    parts = ([], [])
    for a, b in zip(sq, np.roll(sq, -1, axis=0)):
        ua, ub = (a - p) @ m, (b - p) @ m
        parts[0 if ua <= 0 else 1].append(a)
        if (ua < 0 < ub) or (ub < 0 < ua):
            x = a + (b - a) * (ua / (ua - ub))
            parts[0].append(x), parts[1].append(x)
    return np.array(parts[0]), np.array(parts[1])


def valley(angle: float, p, s1: float, s2: float, tilt: float, ridge: bool = False):
    """z = tilt t + max(-s1 u, s2 u) (a ridge: min) over the square, u across the crease through p
    at `angle` degrees, t along it: an exact mesh, the crease an edge. Returns (V, T, d, m, p)."""
    d = np.array([math.cos(math.radians(angle)), math.sin(math.radians(angle))])
    m = np.array([-d[1], d[0]])
    p = np.asarray(p, float)
    sign = -1.0 if ridge else 1.0

    def side(k):
        s = (-s1, s2)[k]
        return lambda q: tilt * ((q - p) @ d) + sign * s * ((q - p) @ m)

    verts, tris = [], []
    for k, poly in enumerate(_split_square(p, m)):
        if len(poly) >= 3:
            v, t = _fan(poly, side(k))
            tris.append(t + sum(len(x) for x in verts)), verts.append(v)
    return np.concatenate(verts), np.concatenate(tris), d, m, p


def contact_line(d, m, p, s1, s2, tilt, rho):
    """The XY line (point, direction) of the tip ball's centre touching both planes, and the
    tip height along it: z(q) = z0 + g . (q - q0)."""
    n = []
    for s in (-s1, s2):  # plane: z = tilt t + s u, normal (-s m - tilt d, 1)
        v = np.array([-s * m[0] - tilt * d[0], -s * m[1] - tilt * d[1], 1.0])
        n.append(v / np.linalg.norm(v))
    # both planes pass through (p, 0); the least-norm offset is across the line (in the normals' span)
    c0 = np.append(p, 0.0) + np.linalg.lstsq(np.array(n), np.array([rho, rho]), rcond=None)[0]
    axis = np.cross(n[0], n[1])
    axis /= np.linalg.norm(axis)
    return c0, axis


def _distance_to_line(q, c0, axis):
    """XY distance of points q (N, 2) to the projected centre line, and the line's tip z there."""
    a2 = axis[:2] / np.linalg.norm(axis[:2])
    rel = q - c0[:2]
    t = rel @ a2
    off = np.abs(rel @ np.array([-a2[1], a2[0]]))
    z = c0[2] + t * axis[2] / np.linalg.norm(axis[:2])
    return off, z, t


def assert_on_contact_line(pts, c0, axis, margin):
    """pts within 0.005 mm of the contact line (XY and tip height), except within `margin` of
    the mesh's border (where the tool also touches its edge); the points' positions along it."""
    off, z, t = _distance_to_line(pts[:, :2], c0, axis)
    inner = (np.abs(pts[:, :2] - W / 2) <= W / 2 - margin).all(axis=1)
    assert off[inner].max(initial=0) <= 0.005, f"the pass strays {off[inner].max():.4f} mm from the contact line"
    assert np.abs(pts[inner, 2] - z[inner]).max(initial=0) <= 0.005, "the pass is off the contact height"
    return t


def _covered(ts: list[np.ndarray]) -> float:
    iv = sorted((float(t.min()), float(t.max())) for t in ts)
    total, hi = 0.0, -math.inf
    for a, b in iv:
        if b > hi:
            total += b - max(a, hi)
            hi = b
    return total


@settings(max_examples=25, deadline=None)
@given(angle=st.floats(0.0, 180.0), px=st.floats(3.5, 6.5), py=st.floats(3.5, 6.5),
       s1=st.floats(0.3, 1.2), s2=st.floats(0.3, 1.2), tilt=st.floats(-0.3, 0.3),
       tapered=st.booleans())
@example(angle=0.0, px=5.0, py=5.0, s1=0.577, s2=0.577, tilt=0.0, tapered=False)  # on the grid
@example(angle=45.0, px=5.0, py=5.0, s1=0.3, s2=1.2, tilt=0.3, tapered=True)
def test_pass_follows_the_two_plane_contact_line(angle, px, py, s1, s2, tilt, tapered):
    tool = TAPERED if tapered else BALL1
    rho = tool.tip_radius if tapered else tool.radius
    V, T, d, m, p = valley(angle, (px, py), s1, s2, tilt)
    tp = pencil_finish((V, T), tool, stock=(0.0, 0.0, W, W))
    c0, axis = contact_line(d, m, p, s1, s2, tilt, rho)
    c0 = c0 - np.array([0.0, 0.0, rho])  # the tip is rho below the centre
    assert tp.passes, "no pass along a crease of 30 degrees and more"
    ts, length = [], 0.0
    h = default_spacing(tool)
    for ps in tp.passes:
        ts.append(assert_on_contact_line(ps.points, c0, axis, tool.radius + 2 * h))
        length += float(np.hypot(*np.diff(ps.points[:, :2], axis=0).T).sum())
    # the contact line inside the square, less the ends where a contact point leaves the mesh
    a2 = axis[:2] / np.linalg.norm(axis[:2])
    box = np.array([[0, 0], [W, 0], [W, W], [0, W]], float)
    span = (box - c0[:2]) @ a2
    inside = [t for t in np.linspace(span.min(), span.max(), 2001)
              if (0 <= c0[0] + t * a2[0] <= W) and (0 <= c0[1] + t * a2[1] <= W)]
    full = inside[-1] - inside[0]
    assert _covered(ts) >= full - 2 * (tool.radius + 4 * h), f"covers {_covered(ts):.2f} of {full:.2f} mm"
    assert length <= 1.02 * full, "the crease is traced once"


@pytest.mark.parametrize("tool", [BALL1, TAPERED], ids=["ball", "tapered"])
def test_no_pass_on_a_ridge_or_a_smooth_bowl(tool):
    V, T, *_ = valley(30.0, (5.0, 5.0), 0.8, 0.8, 0.1, ridge=True)
    assert not pencil_finish((V, T), tool, stock=(0.0, 0.0, W, W)).passes
    x = np.linspace(0, W, 41)
    X, Y = np.meshgrid(x, x)
    Z = ((X - 5) ** 2 + (Y - 5) ** 2) / (2 * 10.0)  # a bowl of radius 10 mm
    V = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    idx = np.arange(X.size).reshape(X.shape)
    a, b, c, e = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    T = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, e])]).astype(np.int32)
    assert not pencil_finish((V, T), tool, stock=(0.0, 0.0, W, W)).passes


def ring_valley(radius=3.0, slope=0.8, n=201):
    x = np.linspace(0, W, n)
    X, Y = np.meshgrid(x, x)
    Z = np.abs(np.hypot(X - 5, Y - 5) - radius) * slope
    V = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    idx = np.arange(X.size).reshape(X.shape)
    a, b, c, e = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    return V, np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, e])]).astype(np.int32)


@pytest.mark.parametrize("tool", [BALL1, TAPERED], ids=["ball", "tapered"])
def test_ring_valley_is_one_closed_pass_in_the_tip_surface_valley(tool):
    V, T = ring_valley()
    tp = pencil_finish((V, T), tool, stock=(0.0, 0.0, W, W))
    assert len(tp.passes) == 1
    pts = tp.passes[0].points
    assert np.allclose(pts[0], pts[-1]), "a closed crease gives a closed pass"
    length = float(np.hypot(*np.diff(pts[:, :2], axis=0).T).sum())
    assert abs(length - 2 * math.pi * 3.0) <= 0.01 * 2 * math.pi * 3.0
    # across the pass, 0.05 mm each side, the tip stands higher: the pass is the valley's bottom
    t = np.gradient(pts[:, :2], axis=0)
    t /= np.hypot(t[:, 0], t[:, 1])[:, None]
    n = np.column_stack([-t[:, 1], t[:, 0]])
    surface = ig.Surface(V, T)
    cutter = ig.BallCutter(1.0, 20.0) if tool is BALL1 else ig.TaperedBallCutter(3.175, 0.25, 5.0, 20.0)
    for side in (-1, 1):
        z = ig.drop_cutter(surface, cutter, pts[:, :2] + side * 0.05 * n)
        assert (z - pts[:, 2]).min() >= 0.01, "a pass point is not at the bottom of the tip surface's valley"


def test_threshold_angle_decides_which_creases_are_traced():
    # bend atan(0.2) * 2 = 22.6 degrees
    V, T, *_ = valley(10.0, (5.0, 5.0), 0.2, 0.2, 0.0)
    assert pencil_finish((V, T), BALL1, stock=(0.0, 0.0, W, W), min_angle=20.0).passes
    none = pencil_finish((V, T), BALL1, stock=(0.0, 0.0, W, W), min_angle=25.0)
    assert not none.passes and "no crease in the region bends 25 degrees" in none.empty_reason


def test_stock_to_leave_lifts_the_pass_by_it():
    V, T, d, m, p = valley(25.0, (5.0, 5.0), 0.7, 0.5, 0.0)
    a = pencil_finish((V, T), BALL1, stock=(0.0, 0.0, W, W))
    b = pencil_finish((V, T), BALL1, stock=(0.0, 0.0, W, W), stock_to_leave=0.2)
    c0, axis = contact_line(d, m, p, 0.7, 0.5, 0.0, BALL1.radius + 0.2)
    c0 = c0 - np.array([0.0, 0.0, BALL1.radius])  # the grown ball's centre, less the real radius
    for ps in b.passes:
        assert_on_contact_line(ps.points, c0, axis, BALL1.radius + 0.2 + 2 * default_spacing(BALL1))
    assert min(float(q.points[:, 2].min()) for q in b.passes) > min(float(q.points[:, 2].min()) for q in a.passes)


def test_boundary_confines_the_passes_and_runs_are_deterministic():
    V, T, *_ = valley(60.0, (5.0, 5.0), 0.6, 0.9, 0.1)
    loop = np.array([[2.0, 2.0], [8.0, 2.0], [8.0, 5.0], [2.0, 5.0]])
    tp = pencil_finish((V, T), BALL1, stock=(0.0, 0.0, W, W), boundary=[loop])
    pts = np.concatenate([q.points for q in tp.passes])
    assert (pts[:, 1] <= 5.0 + 1e-9).all() and (pts[:, 1] >= 2.0 - 1e-9).all()
    again = pencil_finish((V, T), BALL1, stock=(0.0, 0.0, W, W), boundary=[loop])
    assert all(np.array_equal(q.points, r.points) for q, r in zip(tp.passes, again.passes))


def test_bad_settings_are_refused_by_name():
    V, T, *_ = valley(0.0, (5.0, 5.0), 0.5, 0.5, 0.0)
    for kw, match in ((dict(min_angle=0.0), "pencil_angle must be positive"),
                      (dict(min_angle=180.0), "less than 180 degrees"),
                      (dict(spacing=0.0), "pencil_spacing must be positive"),
                      (dict(spacing=1e-4), "raise the grid spacing"),
                      (dict(stock=(5.0, 0.0, 5.0, W)), "stock rectangle .* is empty"),
                      (dict(stock_to_leave=-1.0), "stock to leave")):
        with pytest.raises(ValueError, match=match):
            pencil_finish((V, T), BALL1, **{"stock": (0.0, 0.0, W, W), **kw})
    with pytest.raises(ValueError, match="no usable triangles"):
        pencil_finish((np.zeros((0, 3)), np.zeros((0, 3), np.int32)), BALL1, stock=(0.0, 0.0, W, W))
