"""cam.simulate: the exact (manifold3d) stock simulation and the tool motion it follows."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cam.simulate import Cancelled, cutter_points, simulate_exact, simulate_fast, toolpath_motion
from cam.toolpath import Pass, Toolpath
from cam.tools import Tool

m3 = pytest.importorskip("manifold3d")

FLAT = Tool(name="flat 3", kind="FLAT", diameter=3.0, flute_length=10.0)
BALL = Tool(name="ball 4", kind="BALL", diameter=4.0, flute_length=10.0)
BULL = Tool(name="bull 4", kind="BULL", diameter=4.0, corner_radius=1.0, flute_length=10.0)
VBIT = Tool(name="v 60", kind="V", diameter=6.0, angle=60.0, flute_length=10.0)
TAPERED = Tool(name="taper 4", kind="TAPERED", diameter=4.0, tip_radius=0.5, taper_angle=15.0, flute_length=10.0)
RELIEF_BIT = Tool(name="taper 1/4", kind="TAPERED", diameter=6.35, tip_radius=0.25, taper_angle=3.0,
                  flute_length=30.0)  # its flank ends 56 mm up, far above the height below


def tapered_meridian(tool: Tool, height: float, n: int = 2000) -> list[tuple[float, float]]:
    """The tapered ball nose's meridian section up to `height` (rho, z), finely sampled:
    the tip ball, its tangent flank, the shank."""
    r, a, R = tool.tip_radius, math.radians(tool.taper_angle), tool.radius
    pts = [(r * math.sin(p), r - r * math.cos(p)) for p in np.linspace(0.0, 0.5 * math.pi - a, n)]
    x0, z0 = pts[-1]
    z_top = z0 + (R - x0) / math.tan(a)
    if z_top < height:
        pts += [(R, z_top), (R, height)]
    else:
        pts.append((x0 + (height - z0) * math.tan(a), height))
    return [(0.0, 0.0)] + pts[1:] + [(0.0, height)]


def manifold(V, T):
    man = m3.Manifold(m3.Mesh(vert_properties=V.astype(np.float32), tri_verts=T.astype(np.uint32)))
    assert man.status() == m3.Error.NoError
    return man


def test_motion_follows_the_links():
    p1 = Pass(np.array([[0.0, 0, -1], [5, 0, -1]]))
    p2 = Pass(np.array([[5.0, 1, -1], [0, 1, -1]]), linked=True)
    p3 = Pass(np.array([[0.0, 5, -2], [5, 5, -2]]))
    path = toolpath_motion(Toolpath("t", FLAT, [p1, p2, p3], safe_z=4.0))
    expected = [[0, 0, 4], [0, 0, -1], [5, 0, -1],   # plunge onto the first pass, cut
                [5, 1, -1], [0, 1, -1],               # linked: straight on at feed
                [0, 1, 4], [0, 5, 4], [0, 5, -2],     # retract, rapid, plunge
                [5, 5, -2], [5, 5, 4]]                # cut, final retract
    np.testing.assert_array_equal(path, np.array(expected, dtype=float))
    assert len(toolpath_motion(Toolpath("empty", FLAT, []))) == 0


@pytest.mark.parametrize("tool", [FLAT, BALL, BULL, VBIT, TAPERED, RELIEF_BIT], ids=lambda t: t.name)
def test_cutter_polyhedron_lies_inside_the_cutter(tool):
    H = 8.0
    pts = cutter_points(tool, H, segments=64)
    rho, z = np.hypot(pts[:, 0], pts[:, 1]), pts[:, 2]
    R = tool.radius
    if tool.kind == "V":
        limit = np.minimum(R, z * math.tan(math.radians(tool.angle) / 2))
    elif tool.kind == "TAPERED":
        r, a = tool.tip_radius, math.radians(tool.taper_angle)
        ball = np.sqrt(np.maximum(0.0, z * (2 * r - z)))
        flank = (z - (r - r / math.sin(a))) * math.tan(a)
        limit = np.minimum(R, np.where(z <= r * (1 - math.sin(a)), ball, flank))
    elif tool.kind == "FLAT":
        limit = np.full_like(z, R)
    else:
        r = R if tool.kind == "BALL" else tool.corner_radius
        u = np.clip(r - z, 0, r)
        limit = np.where(z >= r, R, R - r + np.sqrt(np.maximum(r * r - u * u, 0)))
    assert (rho <= limit + 1e-9).all()
    assert z.min() == pytest.approx(0.0) and z.max() == pytest.approx(H)
    hull = m3.Manifold.hull_points(pts)
    if tool.kind == "BALL":
        true = 2 / 3 * math.pi * R**3 + math.pi * R**2 * (H - R)
    elif tool.kind == "FLAT":
        true = math.pi * R**2 * H
    elif tool.kind == "TAPERED":  # the exact solid of revolution, manifold3d's revolve
        true = m3.Manifold.revolve(m3.CrossSection([tapered_meridian(tool, H)]), 1024).volume()
    else:
        true = None
    if true is not None:
        assert hull.volume() == pytest.approx(true, rel=5e-3)
        assert hull.volume() < true


def test_flat_slot_volume():
    # a 3 mm slot 1.5 mm deep from x = 4 to 14 in a 20 x 10 x 5 block
    tp = Toolpath("slot", FLAT, [Pass(np.array([[4.0, 5, 3.5], [14.0, 5, 3.5]]))], safe_z=8.0)
    V, T = simulate_exact((0, 0, 0), (20, 10, 5), [tp])
    assert V.dtype == np.float64 and T.dtype == np.int32
    removed = 20 * 10 * 5 - manifold(V, T).volume()
    true = (10 * 3.0 + math.pi * 1.5**2) * 1.5
    assert removed == pytest.approx(true, rel=3e-3)
    assert removed < true  # the polyhedral cutter lies inside the real one


def test_face_milled_floor_stays_small():
    rows = [Pass(np.array([[-3.0, y, 4.0], [23.0, y, 4.0]] if k % 2 == 0 else [[23.0, y, 4.0], [-3.0, y, 4.0]]),
                 linked=k > 0)
            for k, y in enumerate(np.arange(-1.0, 11.5, 2.0))]
    tp = Toolpath("face", FLAT, rows, safe_z=8.0)
    V, T = simulate_exact((0, 0, 0), (20, 10, 5), [tp], batch=3)
    man = manifold(V, T)
    assert man.volume() == pytest.approx(20 * 10 * 4, rel=1e-9)
    assert len(T) < 200  # a box again, not thousands of coplanar slivers


def test_several_toolpaths_and_v_engraving():
    slot = Toolpath("slot", BALL, [Pass(np.array([[2.0, 2, 4], [18.0, 8, 3]]))], safe_z=8.0)
    vee = Toolpath("vee", VBIT, [Pass(np.array([[2.0, 8, 4.5], [18.0, 2, 4.5]]))], safe_z=8.0)
    V, T = simulate_exact((0, 0, 0), (20, 10, 5), [slot, vee])
    man = manifold(V, T)
    removed = 1000 - man.volume()
    # the V groove alone: width 2 * 0.5 * tan(30 deg), depth 0.5, length ~ sqrt(16^2 + 6^2)
    assert removed > 0.5 * 0.5 * math.tan(math.radians(30)) * 0.5 * 17


def test_matches_the_engine_simulation():
    tp = Toolpath("bull", BULL, [Pass(np.array([[3.0, 3, 3.5], [10.0, 7, 3.0], [17.0, 4, 3.8]]))], safe_z=8.0)
    V, T = simulate_exact((0, 0, 0), (20, 10, 5), [tp], segments=96)
    exact_removed = 1000 - manifold(V, T).volume()
    Vf, Tf = simulate_fast((0, 0, 0), (20, 10, 5), [tp], resolution=0.1)
    fast_removed = 1000 - manifold(Vf, Tf).volume()
    assert fast_removed == pytest.approx(exact_removed, rel=0.01)


def test_progress_cancel_and_bad_input():
    tp = Toolpath("slot", FLAT, [Pass(np.column_stack([np.linspace(2, 18, 30), np.full(30, 5.0), np.full(30, 4.0)]))],
                  safe_z=8.0)
    seen = []
    simulate_exact((0, 0, 0), (20, 10, 5), [tp], progress=lambda f: seen.append(f), batch=10)
    assert seen and seen[-1] == pytest.approx(1.0) and all(np.diff(seen) > 0)
    with pytest.raises(Cancelled):
        simulate_exact((0, 0, 0), (20, 10, 5), [tp], progress=lambda f: False, batch=10)
    with pytest.raises(Cancelled):
        simulate_exact((0, 0, 0), (20, 10, 5), [tp], cancel=lambda: True)
    with pytest.raises(ValueError, match="max y"):
        simulate_exact((0, 0, 0), (20, 0, 5), [tp])
    with pytest.raises(ValueError, match="3 numbers"):
        simulate_exact((0, 0), (20, 10, 5), [tp])
    V, T = simulate_exact((0, 0, 0), (2, 3, 4), [])
    assert manifold(V, T).volume() == pytest.approx(24.0)


def test_the_job_simulation_measures_the_deviation_from_the_model():
    # a flat slot 1.5 mm deep over a model whose top is the slot's floor: the slot's floor is on the
    # model (deviation 0) and the uncut stock top 1.5 mm above it, by either method
    from cam.simulate import simulate_job

    tp = Toolpath("slot", FLAT, [Pass(np.array([[4.0, 5, 3.5], [14.0, 5, 3.5]]))], safe_z=8.0)
    model = (np.array([[-1.0, -1, 3.5], [21, -1, 3.5], [21, 11, 3.5], [-1, 11, 3.5]]),
             np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int32))
    for method in ("FAST", "EXACT"):
        V, T, deviation = simulate_job((0, 0, 0), (20, 10, 5), [tp], method, 0.1, model=model)
        assert deviation.shape == (len(V),)
        top = V[:, 2] > 4.99
        floor = np.abs(V[:, 2] - 3.5) < 1e-3  # the slot's floor (the exact mesh has vertices only on its rim)
        assert top.any() and floor.any()
        assert np.allclose(deviation[top], 1.5, atol=0.02) and np.allclose(deviation[floor], 0.0, atol=0.02)
    assert simulate_job((0, 0, 0), (20, 10, 5), [tp], "FAST", 0.2)[2] is None  # no model, no deviation
    with pytest.raises(ValueError, match="coarser resolution"):
        simulate_job((0, 0, 0), (2000, 2000, 500), [tp], "FAST", 1e-3)
    with pytest.raises(ValueError, match="unknown simulation method 'SLOW'"):
        simulate_job((0, 0, 0), (20, 10, 5), [tp], "SLOW")
