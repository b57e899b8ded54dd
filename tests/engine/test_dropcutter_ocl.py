"""intaglio_native.drop_cutter against opencamlib (PyPI `opencamlib`), all five cutters.

ocl's conventions: CylCutter(diameter, length), BallCutter(diameter, length),
BullCutter(diameter, corner radius, length), ConeCutter(diameter, half angle
in radians, length above the cone), BallConeCutter(tip ball diameter, cone's
top diameter, half angle in radians) for the tapered ball nose (the same
shape as ours: the cone tangent to the ball, up to the shank). Results must
agree to 1e-6 mm.

Where ocl is known to be wrong the test says so and trusts the independent
no-gouge check instead (see test_dropcutter.py for that check on its own):
- ConeCutter on facets steeper than its cone: its facetDrop takes the tip
  contact (the tip lands inside the facet) and does not try its base circle
  (`result = result || ...`), and once a facet contact is found dropCutter
  does not try the corners and edges either (sound for cutters whose facet
  contact is the highest, not for a cone); so the cutter is left too low: it
  gouges. test_v_cutter_disagreements_are_ocl_gouges shows one: ocl's own
  vertexDrop gives our height, its dropCutter the lower facet-tip height.
  Every disagreement on a V cutter must be such a case: ocl lower than us,
  with a point of the mesh provably inside ocl's cone.
- With a length argument L other than 0, ConeCutter puts its rim (base
  circle) contacts exactly L too low, i.e. it gouges by L there (shown by
  test_ocl_cone_length_argument_lowers_rim_contacts); so we pass 0 (our own
  length never changes a drop).
- The same length mistake in ConeCutter's edge test: it finds the point where
  the edge's slope matches the cone's hyperbola with the cutter's whole
  length (cone height + L) in place of the cone's height, so with L other
  than 0 it takes a point of the edge that is not the highest, and leaves
  the cutter too low (test_ocl_cone_length_argument_lowers_edge_contacts).
  BallConeCutter builds its cone with L > 0, so its edge contacts on the
  flank are too low: it gouges there (as much as 1e-3 mm on 10 mm edges),
  and it shares ConeCutter's facet shortcut. Every disagreement on a
  tapered cutter must be ocl lower than us, with a point of the mesh
  provably inside ocl's cutter, as for the V.
"""
from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import intaglio_native as ig

ocl = pytest.importorskip("opencamlib")

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"


def _load(name: str):
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, FIXTURES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


ref = _load("dropcutter_reference")
ocl_batch_drop = _load("ocl_peer").ocl_batch_drop
TOL = 1e-6


def pair(kind: str, d: float, corner: float = 0.0, angle: float = 90.0):
    """(our cutter, ocl's equivalent)."""
    if kind == "flat":
        return ig.FlatCutter(d, 20.0), ocl.CylCutter(d, 20.0)
    if kind == "ball":
        return ig.BallCutter(d, 20.0), ocl.BallCutter(d, 20.0)
    if kind == "bull":
        return ig.BullCutter(d, corner, 20.0), ocl.BullCutter(d, corner, 20.0)
    if kind == "tapered":  # corner: the tip radius; angle: the taper per side
        return (ig.TaperedBallCutter(d, corner, angle, 20.0),
                ocl.BallConeCutter(2 * corner, d, math.radians(angle)))
    return ig.VCutter(d, angle, 20.0), ocl.ConeCutter(d, math.radians(angle / 2.0), 0.0)


def ocl_triangle_drop(cutter, tri: np.ndarray, xy: np.ndarray, floor: float) -> np.ndarray:
    t = ocl.Triangle(*(ocl.Point(*map(float, p)) for p in tri))
    out = np.empty(len(xy))
    for i, (x, y) in enumerate(xy):
        cl = ocl.CLPoint(float(x), float(y), floor)
        cutter.dropCutter(cl, t)
        out[i] = cl.z
    return out


coord = st.floats(-5.0, 5.0, allow_nan=False, allow_infinity=False)


@st.composite
def triangles(draw):
    p = np.array([[draw(coord), draw(coord), draw(coord)] for _ in range(3)])
    style = draw(st.sampled_from(["any", "steep", "near_vertical", "level"]))
    if style == "steep":
        p[:, 2] *= draw(st.floats(3.0, 30.0))
    elif style == "near_vertical":
        eps = draw(st.floats(1e-7, 1e-2))
        p[1, :2] = p[0, :2] + eps * np.array([draw(st.floats(-1, 1)), draw(st.floats(-1, 1))])
        p[1, 2] = p[0, 2] + draw(st.floats(2.0, 10.0))
    elif style == "level":
        p[:, 2] = p[0, 2]
    return p


def _check_v_disagreements(ours, theirs, cutter, V, T, xy):
    """Where ocl's cone (or ball-cone) disagrees with ours, prove that ocl gouges and we do not.

    Our contact point is a point of the mesh (checked) on our cutter's surface
    (checked), so with ocl's tip lower by dz that point is dz inside ocl's
    cone. Our own result is checked against dense samples for gouges.
    Returns the number of disagreements."""
    bad = np.abs(ours - theirs) > TOL
    if not bad.any():
        return 0
    assert np.all(theirs[bad] < ours[bad]), f"ocl higher than us on a {cutter.kind} cutter: not the known ocl bug"
    z, cc, kind = ig.drop_cutter_contacts(ig.Surface(V, T), cutter, xy[bad], floor=-1e3)
    np.testing.assert_array_equal(z, ours[bad])
    assert np.all(kind != 0)
    assert np.all(ref.on_mesh(V, T, cc, tol=1e-7))
    kind_name, R, r, half = ref.cutter_params(cutter)
    rho = np.hypot(cc[:, 0] - xy[bad, 0], cc[:, 1] - xy[bad, 1])
    assert np.all(rho <= R * (1 + 1e-9))
    on_our_cone = cc[:, 2] - ref.profile_height(kind_name, R, r, half, np.minimum(rho, R))
    np.testing.assert_allclose(on_our_cone, z, rtol=0, atol=1e-9)
    # so ocl's cone at that radius is below the mesh point by ours - theirs > TOL
    assert np.all(cc[:, 2] - (theirs[bad] + ref.profile_height(kind_name, R, r, half, np.minimum(rho, R))) > TOL / 2)
    near = ref.triangles_near(V, T, xy[bad], cutter.radius)
    grid = ref.SampleGrid(ref.dense_samples(V, near, 0.02), cutter.radius)
    assert np.all(ref.gouge_depths(cutter, grid, xy[bad], ours[bad]) <= 1e-9)
    return int(bad.sum())


CONE_LIKE = ("v", "tapered")  # compared through _check_v_disagreements


@pytest.mark.parametrize("kind", ["flat", "ball", "bull", "v", "tapered"])
@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tri=triangles(), d=st.floats(0.5, 12.0), corner_frac=st.floats(0.02, 1.0),
       angle=st.floats(20.0, 160.0), seed=st.integers(0, 2**31))
def test_random_triangles_match_ocl(kind, tri, d, corner_frac, angle, seed):
    if kind == "tapered":  # tip radius below half the diameter, taper 2.5-40 degrees per side
        ours_c, ocl_c = pair(kind, d, 0.98 * corner_frac * d / 2, angle / 4)
    else:
        ours_c, ocl_c = pair(kind, d, corner_frac * d / 2, angle)
    T = np.array([[0, 1, 2]])
    assume(ig.Surface(tri, T).triangle_count == 1)
    rng = np.random.default_rng(seed)
    xy = np.concatenate([rng.uniform(-5 - d / 2, 5 + d / 2, (15, 2)), tri[:, :2] + 1e-3])
    floor = -1000.0
    ours = ig.drop_cutter(ig.Surface(tri, T), ours_c, xy, floor=floor)
    theirs = ocl_triangle_drop(ocl_c, tri, xy, floor)
    if kind in CONE_LIKE:
        _check_v_disagreements(ours, theirs, ours_c, tri, T, xy)
    else:
        diff = np.abs(ours - theirs)
        assert diff.max() <= TOL, f"differs from ocl by {diff.max():.3g} mm at {xy[int(np.argmax(diff))]}"


def test_v_cutter_disagreements_are_ocl_gouges():
    """A fixed case of ocl's cone bug, so the V comparison above is known to exercise it."""
    tri = np.array([[-2.8783381655019955, 0.9532174750225799, 1.2360006823382803],
                    [1.5857986280760894, -3.85003024966751, -10.472398199845394],
                    [4.755274904159574, 3.213015645453737, 9.179181958092123]])
    xy = np.array([[3.048806114842293, 1.6994411106662293]])
    T = np.array([[0, 1, 2]])
    ours_c, ocl_c = pair("v", 6.0, angle=90.0)
    z, cc, kind = ig.drop_cutter_contacts(ig.Surface(tri, T), ours_c, xy, floor=-100.0)
    assert kind[0] == ig.CONTACT_VERTEX
    np.testing.assert_allclose(cc[0], tri[2])
    theirs = ocl_triangle_drop(ocl_c, tri, xy, -100.0)
    assert theirs[0] < z[0] - 1.0
    # ocl's own vertex test agrees with us; its dropCutter never ran it
    cl = ocl.CLPoint(float(xy[0, 0]), float(xy[0, 1]), -100.0)
    ocl_c.vertexDrop(cl, ocl.Triangle(*(ocl.Point(*map(float, p)) for p in tri)))
    assert cl.z == pytest.approx(z[0], abs=TOL)
    assert _check_v_disagreements(z, theirs, ours_c, tri, T, xy) == 1


@pytest.mark.parametrize("kind", ["flat", "ball", "bull", "v", "tapered"])
def test_relief_matches_ocl(kind):
    V, T = ref.relief(31, size=30.0, amplitude=1.5)  # 1800 triangles over 30 x 30 mm
    ours_c, ocl_c = pair(kind, 6.0, 1.0, 60.0) if kind != "tapered" else pair(kind, 6.35, 0.25, 5.0)
    rng = np.random.default_rng(5)
    xy = rng.uniform(-2.0, 32.0, (250, 2))
    floor = -50.0
    ours = ig.drop_cutter(ig.Surface(V, T), ours_c, xy, floor=floor)
    theirs = ocl_batch_drop(ocl_c, V, T, xy, floor)
    if kind in CONE_LIKE:
        _check_v_disagreements(ours, theirs, ours_c, V, T, xy)
    else:
        np.testing.assert_allclose(ours, theirs, rtol=0, atol=TOL)


@pytest.mark.parametrize("kind", ["flat", "ball", "bull", "v", "tapered"])
def test_suzanne_matches_ocl(kind):
    with np.load(FIXTURES / "suzanne.npz") as data:
        V, T = data["vertices"], data["triangles"]
    ours_c, ocl_c = pair(kind, 4.0, 0.5, 60.0) if kind != "tapered" else pair(kind, 4.0, 0.4, 8.0)
    xs, ys = np.meshgrid(np.linspace(-30, 30, 31), np.linspace(-22, 22, 23))
    xy = np.stack([xs.ravel(), ys.ravel()], axis=1) + 0.0123  # off the symmetry plane
    floor = -30.0
    ours = ig.drop_cutter(ig.Surface(V, T), ours_c, xy, floor=floor)
    theirs = ocl_batch_drop(ocl_c, V, T, xy, floor)
    if kind in CONE_LIKE:
        _check_v_disagreements(ours, theirs, ours_c, V, T, xy)
    else:
        np.testing.assert_allclose(ours, theirs, rtol=0, atol=TOL)


def test_ocl_cone_length_argument_lowers_rim_contacts():
    """Why we pass length 0 to ocl's ConeCutter: its rim contact subtracts the length too."""
    tri = np.array([[0.44220985572664606, -1.49747995627206, 1.770293483531354],
                    [-1.8484875223800055, -3.5208115809628158, -4.14561954685542],
                    [-2.339353128537115, 1.8100565662445653, -3.2553785755672]])
    xy = np.array([[-4.673942766429965, -3.693137611279912]])
    ours_c = ig.VCutter(6.0, 90.0, 20.0)
    z, cc, kind = ig.drop_cutter_contacts(ig.Surface(tri, np.array([[0, 1, 2]])), ours_c, xy, floor=-100.0)
    assert kind[0] == ig.CONTACT_SHAFT  # the cone's rim on the triangle's edge
    for length in (0.0, 5.0, 20.0):
        theirs = ocl_triangle_drop(ocl.ConeCutter(6.0, math.pi / 4, length), tri, xy, -100.0)
        assert theirs[0] == pytest.approx(z[0] - length, abs=TOL)


def _lone_edge(p1, p2):
    """An edge over a thin fin whose lower corner is 1000 mm down: only the edge can hold a cutter."""
    p1, p2 = np.asarray(p1, dtype=float), np.asarray(p2, dtype=float)
    V = np.array([p1, p2, 0.5 * (p1 + p2) - np.array([0, 0, 1000.0])])
    return V, np.array([[0, 1, 2]])


def _edge_max(cutter, p1, p2, x, y, n=400001):
    """The highest tip any point of the edge holds, by dense sampling (a lower bound, within ~1e-9 here)."""
    kind_name, R, r, half = ref.cutter_params(cutter)
    s = np.linspace(0.0, 1.0, n)[:, None]
    q = np.asarray(p1, dtype=float) + s * (np.asarray(p2, dtype=float) - np.asarray(p1, dtype=float))
    rho = np.hypot(q[:, 0] - x, q[:, 1] - y)
    ok = rho <= R
    return float(np.max(q[ok, 2] - ref.profile_height(kind_name, R, r, half, rho[ok])))


def test_ocl_cone_length_argument_lowers_edge_contacts():
    """Why ocl's BallConeCutter gouges on edges: ConeCutter's edge test with a length argument.

    One rising edge 1 mm beside the cutter axis, contact on the cone's flank.
    With length 0 ocl's ConeCutter agrees with our V cutter and with the
    sampled maximum along the edge; with a length it is lower than a point
    of the edge allows (it gouges), and BallConeCutter (which gives its cone
    a length) is lower than our tapered cutter and the sampled maximum by as
    much. Our tapered cutter's height is the sampled maximum."""
    p1, p2 = (-5.0, 1.0, 0.0), (5.0, 1.0, 2.0)
    V, T = _lone_edge(p1, p2)
    surface = ig.Surface(V, T)
    tri = ocl.Triangle(*(ocl.Point(*map(float, p)) for p in V))

    def ocl_edge(cutter):
        cl = ocl.CLPoint(0.0, 0.0, -500.0)
        cutter.dropCutter(cl, tri)
        return cl.z

    vee = ig.VCutter(6.0, 20.0, 20.0)
    z_v = ig.drop_cutter(surface, vee, [[0.0, 0.0]], floor=-500.0)[0]
    assert z_v == pytest.approx(_edge_max(vee, p1, p2, 0.0, 0.0), abs=1e-8)
    assert ocl_edge(ocl.ConeCutter(6.0, math.radians(10.0), 0.0)) == pytest.approx(z_v, abs=TOL)
    assert ocl_edge(ocl.ConeCutter(6.0, math.radians(10.0), 30.0)) < z_v - 1e-4
    taper = ig.TaperedBallCutter(6.0, 0.5, 10.0, 20.0)
    z_t, cc, kind = ig.drop_cutter_contacts(surface, taper, [[0.0, 0.0]], floor=-500.0)
    assert kind[0] == ig.CONTACT_EDGE and math.hypot(cc[0, 0], cc[0, 1]) > 0.5  # on the flank
    assert z_t[0] == pytest.approx(_edge_max(taper, p1, p2, 0.0, 0.0), abs=1e-8)
    theirs = ocl_edge(ocl.BallConeCutter(1.0, 6.0, math.radians(10.0)))
    assert theirs < z_t[0] - 1e-4
    assert _check_v_disagreements(z_t, np.array([theirs]), taper, V, T, np.array([[0.0, 0.0]])) == 1
