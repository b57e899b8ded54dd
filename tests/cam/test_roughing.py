"""3D roughing (cam.roughing) replayed in a heightmap of the stock written here (numpy only).

The replay knows nothing of the engine: the stock is a grid of cell heights (cell centres
CELL mm apart) starting at the stock top; every move lowers each cell to the tool's surface
over it (flat or bull profile at the cell centre's distance from the move). Level moves are
cut in one piece (the distance to the segment is exact), sloped ones (helices, ramps) in
pieces at most CELL long in XY and 0.02 mm in Z, each taken at its lower end (which only
makes the depth checks stricter). A pass reached by a rapid begins with a vertical plunge
from safe Z at its first point. Checked on the demo relief's shape (a 1 mm grid of
examples/demo.py's relief_arrays) and on seeded random terrains:

(a) depth: no move cuts a cell more than stepdown (+ 1e-6) below the height that earlier
    moves left it at;
(b) plunges: no vertical move goes more than 0.5 mm into the material under the tool;
(c) stock to leave: every tool position sampled along the passes (every 0.25 mm) is at or
    above the drop-cutter height of the grown cutter (the tool grown by stock to leave) plus
    the lift, within 1e-4 mm: by our engine at every sample, and by opencamlib at the
    OCL_POINTS tightest samples and as many random ones (which must also agree with ours to
    1e-6 mm); so the tool never comes closer than stock_to_leave to the model. And the
    roughed heightmap H against E, the lowest surface the tool can leave with its centre
    inside the documented limit (the stock grown by max(0, r - stepover)):
    E(p) = min over grid centres c within r of p of (g(c) + profile(|p - c|)), g the grown
    cutter's drop height plus the lift, E clipped to [last level, stock top]. Everywhere
    H >= E - (the grid's own error: the slope of g times half a cell's diagonal), and
    H <= E + the largest level spacing + 0.05 mm on at least 99.5% of the cells;
(d) climb: before each level cutting move, the heightmap just outside the tool's edge 45
    degrees ahead to its right and to its left (where the tool is about to cut, not yet
    reached by this pass): material above the tool on the left only is conventional milling,
    on the right only climb; conventional must stay under 1% of the two;
(e) bad inputs raise ValueError naming the problem.
"""
from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import opencamlib as ocl
import pytest

import intaglio_native as ig
from intaglio.cam import operations, roughing
from intaglio.cam.cutters import offset_cutter
from intaglio.cam.operations import OperationInputs
from intaglio.cam.tools import Tool

CELL = 0.25
OCL_POINTS = 150  # opencamlib's bull drop-cutter takes ~30 ms a point on these meshes
ROOT = Path(__file__).resolve().parents[2]
FLAT6 = Tool(name="Flat 6 mm", kind="FLAT", diameter=6.0)
BULL6 = Tool(name="Bull 6 mm", kind="BULL", diameter=6.0, corner_radius=1.0)


def _load(name: str, path: Path):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


ocl_batch_drop = _load("ocl_peer", ROOT / "tests" / "fixtures" / "ocl_peer.py").ocl_batch_drop


def demo_relief(**kw):
    return _load("intaglio_demo", ROOT / "examples" / "demo.py").relief_arrays(**kw)


def terrain(seed: int, size=(60.0, 50.0), step=1.0, depth=9.0, margin=6.0):
    """A random smooth terrain below z = 0 (sum of Gaussian hills and pits), a grid mesh.

    It covers the box (0, 0)-size and `margin` mm around it, like a tile cut from a larger
    terrain: over a stock of that box the drop-cutter height has no cliff at a mesh edge
    (which a grid of cell centres could not resolve).
    """
    rng = np.random.default_rng(seed)
    nx, ny = int((size[0] + 2 * margin) / step) + 1, int((size[1] + 2 * margin) / step) + 1
    X, Y = np.meshgrid(np.linspace(-margin, size[0] + margin, nx), np.linspace(-margin, size[1] + margin, ny))
    Z = np.zeros_like(X)
    for _ in range(7):
        cx, cy = rng.uniform(0, size[0]), rng.uniform(0, size[1])
        w, h = rng.uniform(4, 12), rng.uniform(-1, 1)
        Z += h * np.exp(-((X - cx) ** 2 + (Y - cy) ** 2) / (2 * w * w))
    Z = -depth + depth * (Z - Z.min()) / (Z.max() - Z.min())
    V = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    idx = np.arange(nx * ny).reshape(ny, nx)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    T = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])]).astype(np.int32)
    return V, T


def profile(tool: Tool, dist: np.ndarray) -> np.ndarray:
    """Height of the tool's surface above its tip at `dist` from its axis (inf beyond its radius)."""
    out = np.full(dist.shape, np.inf)
    inside = dist <= tool.radius
    if tool.kind == "FLAT":
        out[inside] = 0.0
        return out
    cr = tool.corner_radius
    flat = tool.radius - cr
    u = np.clip(dist - flat, 0.0, None)
    out[inside] = cr - np.sqrt(np.maximum(cr * cr - u[inside] ** 2, 0.0))
    return out


class Replay:
    """The stock as a heightmap, cut by a toolpath's moves; records what the checks need."""

    def __init__(self, lo, hi, tool: Tool):
        self.x0, self.y0, self.tool = lo[0], lo[1], tool
        nx, ny = int(math.ceil((hi[0] - lo[0]) / CELL)), int(math.ceil((hi[1] - lo[1]) / CELL))
        self.xc = lo[0] + CELL * (np.arange(nx) + 0.5)
        self.yc = lo[1] + CELL * (np.arange(ny) + 0.5)
        self.h = np.full((ny, nx), float(hi[2]))
        self.max_depth = 0.0
        self.max_plunge = 0.0
        self.sides = {"climb": 0, "conventional": 0, "slot": 0, "air": 0}

    def _window(self, xmin, xmax, ymin, ymax):
        r = self.tool.radius
        i0 = max(0, int(np.searchsorted(self.xc, xmin - r)))
        i1 = int(np.searchsorted(self.xc, xmax + r, side="right"))
        j0 = max(0, int(np.searchsorted(self.yc, ymin - r)))
        j1 = int(np.searchsorted(self.yc, ymax + r, side="right"))
        return j0, j1, i0, i1

    def height_at(self, p) -> float:
        i = int(np.clip((p[0] - self.x0) // CELL, 0, len(self.xc) - 1))
        j = int(np.clip((p[1] - self.y0) // CELL, 0, len(self.yc) - 1))
        inside = self.xc[0] - CELL <= p[0] <= self.xc[-1] + CELL and self.yc[0] - CELL <= p[1] <= self.yc[-1] + CELL
        return float(self.h[j, i]) if inside else -np.inf

    def piece(self, a, b, vertical=False):
        """Cut a straight piece a -> b (tip points) taken at its lower z; returns its depth of cut."""
        z = min(a[2], b[2])
        j0, j1, i0, i1 = self._window(min(a[0], b[0]), max(a[0], b[0]), min(a[1], b[1]), max(a[1], b[1]))
        if j0 >= j1 or i0 >= i1:
            return 0.0
        X = self.xc[None, i0:i1] - a[0]
        Y = self.yc[j0:j1, None] - a[1]
        dx, dy = b[0] - a[0], b[1] - a[1]
        dd = dx * dx + dy * dy
        t = 0.0 if dd == 0 else np.minimum(np.maximum((X * dx + Y * dy) / dd, 0.0), 1.0)
        dist = np.hypot(X - t * dx, Y - t * dy)
        surf = z + profile(self.tool, dist)
        old = self.h[j0:j1, i0:i1]
        depth = float(np.max(old - surf, initial=0.0))
        if vertical:
            self.max_plunge = max(self.max_plunge, depth)
        else:
            self.max_depth = max(self.max_depth, depth)
        np.minimum(old, surf, out=old)
        return depth

    def classify(self, a, b):
        """Which side of the move a -> b the material it is about to engage lies on (before the move).

        The probes are just outside the tool's edge at a, 45 degrees ahead to its right and left:
        the tool sweeps them as it goes on, and nothing of this pass has reached them yet.
        """
        d = np.array([b[0] - a[0], b[1] - a[1]])
        n = float(np.hypot(*d))
        if n < 1e-9:
            return
        u = d / n
        right = np.array([u[1], -u[0]])
        rho = self.tool.radius + CELL
        c = math.sqrt(0.5)
        top = a[2] + float(profile(self.tool, np.array([c * rho]))[0]) + 0.05
        r_uncut = self.height_at(a[:2] + rho * c * (u + right)) > top
        l_uncut = self.height_at(a[:2] + rho * c * (u - right)) > top
        key = ("slot" if l_uncut else "climb") if r_uncut else ("conventional" if l_uncut else "air")
        self.sides[key] += 1

    def run(self, toolpath):
        here = None
        for p in toolpath.passes:
            pts = p.points
            if p.linked and here is not None:
                self._move(here, pts[0])
            else:
                self.piece(np.array([*pts[0, :2], toolpath.safe_z]), pts[0], vertical=True)
            for a, b in zip(pts[:-1], pts[1:]):
                self._move(a, b)
            here = pts[-1]

    def _move(self, a, b):
        if np.hypot(*(b[:2] - a[:2])) < 1e-12:
            if b[2] < a[2]:
                self.piece(a, b, vertical=True)
            return
        if abs(b[2] - a[2]) < 1e-9:  # a level move: exact in one piece
            self.classify(a, b)
            self.piece(a, b)
            return
        n = max(1, int(math.ceil(max(np.hypot(*(b[:2] - a[:2])) / CELL, abs(b[2] - a[2]) / 0.02))))
        pts = a[None, :] + (b - a)[None, :] * np.linspace(0, 1, n + 1)[:, None]
        for p, q in zip(pts[:-1], pts[1:]):
            self.piece(p, q)


def ocl_cutter(tool: Tool, leave: float):
    d = tool.diameter + 2 * leave
    if tool.kind == "FLAT":
        return ocl.CylCutter(d, 30.0) if leave == 0 else ocl.BullCutter(d, leave, 30.0)
    return ocl.BullCutter(d, tool.corner_radius + leave, 30.0)


def path_samples(toolpath, step=0.25):
    pts = []
    for p in toolpath.passes:
        P = p.points
        for a, b in zip(P[:-1], P[1:]):
            n = max(1, int(math.ceil(np.hypot(*(b[:2] - a[:2])) / step)))
            pts.append(a[None, :] + (b - a)[None, :] * np.linspace(0, 1, n, endpoint=False)[:, None])
        pts.append(P[-1:])
    return np.concatenate(pts)


def levels_of(toolpath):
    return sorted({round(float(z), 9) for p in toolpath.passes for z in p.points[:, 2]})


def check_roughing(V, T, tool, lo, hi, stepdown, stepover, leave, **kw):
    tp = roughing.rough((V, T), tool, lo, hi, stepdown=stepdown, stepover=stepover, stock_to_leave=leave,
                        sampling=kw.pop("sampling", 0.5), **kw)
    assert tp.passes and tp.kind == "ROUGHING"
    rp = Replay(lo, hi, tool)
    rp.run(tp)
    # (a) and (b)
    assert rp.max_depth <= stepdown + 1e-6, f"a move cuts {rp.max_depth:.4f} mm into uncut stock"
    assert rp.max_plunge <= 0.5, f"a plunge goes {rp.max_plunge:.4f} mm into uncut stock"
    # (c) no tool position nearer the model than stock to leave: our drop-cutter of the grown
    # cutter at every sample, opencamlib's at the OCL_POINTS tightest ones and as many random ones.
    floor = float(lo[2]) - 100.0
    grown, lift = offset_cutter(tool, leave)
    surface = ig.Surface(V, T)
    S = path_samples(tp)
    S = S[S[:, 2] < hi[2]]  # above the stock top nothing can be touched
    ours = ig.drop_cutter(surface, grown, S[:, :2]) + lift
    margin = S[:, 2] - ours
    assert margin.min() >= -1e-4, f"the tool comes {-margin.min():.5f} mm closer to the model than stock to leave"
    rng = np.random.default_rng(0)
    pick = np.unique(np.concatenate([np.argsort(margin)[:OCL_POINTS], rng.choice(len(S), OCL_POINTS)]))
    theirs = ocl_batch_drop(ocl_cutter(tool, leave), V, T, S[pick, :2], floor) + lift
    touched = theirs > floor + 1
    assert np.all(np.isfinite(ours[pick]) == touched)
    assert np.allclose(theirs[touched], ours[pick][touched], atol=1e-6)
    assert (S[pick, 2] - np.where(touched, theirs, -np.inf)).min() >= -1e-4
    # the roughed surface against the lowest surface the tool can leave
    # Centres up to r + 1 mm outside the stock (lead-ins) count too: g on a grid padded by that.
    pad = int(math.ceil((tool.radius + 1.5) / CELL))
    xs = np.concatenate([rp.xc[0] - CELL * np.arange(pad, 0, -1), rp.xc, rp.xc[-1] + CELL * np.arange(1, pad + 1)])
    ys = np.concatenate([rp.yc[0] - CELL * np.arange(pad, 0, -1), rp.yc, rp.yc[-1] + CELL * np.arange(1, pad + 1)])
    X, Y = np.meshgrid(xs, ys)
    g = ig.drop_cutter(surface, grown, np.column_stack([X.ravel(), Y.ravel()])).reshape(X.shape) + lift
    # The documented limit of the centres: the stock grown by `out` (and half a cell, so that the grid
    # has centres in the band along that limit that a tool grazing the model's edge can use).
    out = max(0.0, tool.radius - stepover) + 0.5 * CELL
    beyond = (X < lo[0] - out) | (X > hi[0] + out) | (Y < lo[1] - out) | (Y > hi[1] + out)
    E = envelope(np.where(beyond, np.inf, g), tool)[pad:-pad, pad:-pad]
    g = g[pad:-pad, pad:-pad]
    bottom = min(levels_of(tp))
    E = np.clip(E, bottom, float(hi[2]))  # never below the last level, never above the stock
    spacing = float(-np.diff([float(hi[2])] + roughing.level_list(float(hi[2]), bottom, stepdown)).min())
    diff = rp.h - E
    # E takes its minimum over grid centres only; the tool's centres lie between them, lower by up
    # to the slope of g times half a cell's diagonal.
    gy, gx = np.gradient(np.where(np.isfinite(g), g, bottom), CELL)
    grid_error = 0.01 + CELL / math.sqrt(2) * min(4.0, float(np.hypot(gx, gy).max()))
    assert diff.min() >= -grid_error, (f"the roughed surface is {-diff.min():.3f} mm below the reachable "
                                       f"envelope (grid error {grid_error:.3f} mm)")
    frac = float(np.mean(diff <= spacing + 0.05))
    assert frac >= 0.995, (f"only {frac:.2%} of the stock is within the level spacing {spacing:g} mm of the "
                           f"reachable surface (max {diff.max():.3f} mm)")
    # (d) climb
    s = rp.sides
    assert s["conventional"] <= 0.01 * max(1, s["climb"] + s["conventional"]), f"climb oracle: {s}"
    return tp, rp, diff


def envelope(g, tool):
    """min over centres c within r of p of g(c) + profile(|p - c|), on the grid."""
    n = int(math.ceil(tool.radius / CELL))
    E = np.full(g.shape, np.inf)
    ny, nx = g.shape
    for dj in range(-n, n + 1):
        for di in range(-n, n + 1):
            dist = CELL * math.hypot(di, dj)
            if dist > tool.radius:
                continue
            add = float(profile(tool, np.array([dist]))[0])
            src = g[max(0, dj):ny + min(0, dj), max(0, di):nx + min(0, di)]
            dst = E[max(0, -dj):ny + min(0, -dj), max(0, -di):nx + min(0, -di)]
            np.minimum(dst, src + add, out=dst)
    return E


def test_demo_relief_roughs_within_the_rules():
    V, T = demo_relief(step=1.0)  # the demo's shape on a 1 mm grid (opencamlib is slow on the 0.5 mm one)
    lo = np.array([0.0, 0.0, -8.0])
    hi = np.array([100.0, 80.0, float(V[:, 2].max())])
    tp, rp, diff = check_roughing(V, T, FLAT6, lo, hi, stepdown=2.0, stepover=2.4, leave=0.5)
    zs = levels_of(tp)
    assert abs(min(zs) - (-7.5)) < 1e-5  # the relief's floor (z = -8) plus 0.5 mm to leave


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_random_terrains_rough_within_the_rules(seed):
    V, T = terrain(seed)
    lo = np.array([0.0, 0.0, -9.5])
    hi = np.array([60.0, 50.0, 0.5])
    check_roughing(V, T, FLAT6, lo, hi, stepdown=2.5, stepover=2.4, leave=0.4)


def test_bull_end_mill_on_a_terrain():
    V, T = terrain(7)
    lo = np.array([0.0, 0.0, -9.0])
    hi = np.array([60.0, 50.0, 0.0])
    check_roughing(V, T, BULL6, lo, hi, stepdown=2.0, stepover=3.0, leave=0.3)


def test_terrace_adds_a_contour_at_the_last_level():
    V, T = demo_relief(step=1.0)
    lo, hi = np.array([0.0, 0.0, -8.0]), np.array([100.0, 80.0, 0.0])
    plain = roughing.rough((V, T), FLAT6, lo, hi, stepdown=3.0, stepover=2.4, stock_to_leave=0.3)
    tp, _, _ = check_roughing(V, T, FLAT6, lo, hi, stepdown=3.0, stepover=2.4, leave=0.3, terrace=True)
    extra = tp.passes[len(plain.passes):]
    assert extra and all(np.allclose(p.points[:, 2], -7.7, atol=1e-5) for p in extra)
    # Along the islands' outline: the grown cutter touches the model there, apart from the stretches
    # along the boundary (the stock edge).
    grown, lift = offset_cutter(FLAT6, 0.3)
    pts = np.concatenate([p.points for p in extra])
    h = ig.drop_cutter(ig.Surface(V, T), grown, pts[:, :2]) + lift
    touching = np.abs(h - pts[:, 2]) < 0.05
    assert touching.mean() > 0.5


def test_same_bits_at_any_thread_count_and_through_compute():
    V, T = terrain(5, size=(30.0, 25.0))
    lo, hi = np.array([0.0, 0.0, -9.0]), np.array([30.0, 25.0, 0.0])
    one = roughing.rough((V, T), FLAT6, lo, hi, stepdown=3.0, stepover=2.4, stock_to_leave=0.5, threads=1)
    inputs = OperationInputs(vertices=V, triangles=T, stock_min=lo, stock_max=hi)
    assert operations.unavailable_reason("ROUGHING") is None
    [many] = operations.compute("ROUGHING", inputs, FLAT6, {"stepdown": 3.0, "stepover": 2.4, "stock_to_leave": 0.5})
    assert len(one.passes) == len(many.passes)
    for a, b in zip(one.passes, many.passes):
        assert a.linked == b.linked and np.array_equal(a.points, b.points)


def test_progress_and_cancel():
    V, T = terrain(6, size=(30.0, 25.0))
    lo, hi = np.array([0.0, 0.0, -9.0]), np.array([30.0, 25.0, 0.0])
    seen = []
    roughing.rough((V, T), FLAT6, lo, hi, stepdown=3.0, stepover=2.4, progress=seen.append)
    assert seen and max(seen) <= 1.0 and seen == sorted(seen)
    token = ig.CancelToken()
    token.cancel()
    with pytest.raises(ig.Cancelled):
        roughing.rough((V, T), FLAT6, lo, hi, stepdown=3.0, stepover=2.4, cancel=token)


@pytest.mark.parametrize("change, message", [
    (dict(tool=Tool(name="Ball 6 mm", kind="BALL", diameter=6.0)), "flat or bull end mill"),
    (dict(tool=Tool(name="V 60", kind="V", diameter=6.0, angle=60.0)), "flat or bull end mill"),
    (dict(tool=Tool(name="Flat 40 mm", kind="FLAT", diameter=40.0)), "larger than the stock"),
    (dict(stepdown=0.0), "stepdown must be positive"),
    (dict(stepdown=-1.0), "stepdown must be positive"),
    (dict(stepover=6.5), "stepover 6.5 mm is larger than the diameter"),
    (dict(stock_to_leave=12.0), "thinner than the stock to leave"),
    (dict(lo=np.array([200.0, 0.0, -9.0]), hi=np.array([230.0, 25.0, 0.0])), "outside the stock"),
    (dict(lo=np.array([0.0, 0.0, 5.0]), hi=np.array([30.0, 25.0, 10.0])), "outside the stock"),
    (dict(lo=np.array([0.0, 0.0, -30.0]), hi=np.array([30.0, 25.0, -20.0])), "nothing to rough"),
    (dict(lo=np.array([0.0, 0.0, -9.5]), hi=np.array([30.0, 25.0, -8.95])), "nothing to rough"),
])
def test_bad_inputs_are_refused_by_name(change, message):
    V, T = terrain(5, size=(30.0, 25.0))
    args = dict(tool=FLAT6, lo=np.array([0.0, 0.0, -9.0]), hi=np.array([30.0, 25.0, 0.0]), stepdown=3.0,
                stepover=2.4, stock_to_leave=0.5)
    args.update(change)
    with pytest.raises(ValueError, match=message):
        roughing.rough((V, T), args["tool"], args["lo"], args["hi"], stepdown=args["stepdown"],
                       stepover=args["stepover"], stock_to_leave=args["stock_to_leave"])


def _even_odd_area(loops):
    from shapely.geometry import Polygon

    region = Polygon()
    for L in loops:
        region = region.symmetric_difference(Polygon(L))
    return region


@pytest.mark.parametrize("seed", range(6))
def test_region_difference_matches_shapely(seed):
    from shapely.geometry import Polygon

    from intaglio.cam import outlines

    rng = np.random.default_rng(seed)
    box = np.array([[0.0, 0.0], [30.0, 0.0], [30.0, 20.0], [0.0, 20.0]])
    circles = []
    while len(circles) < 8:  # disjoint circles, many crossing the box's edges
        c, r = rng.uniform([-4, -4], [34, 24]), rng.uniform(1.0, 5.0)
        if all(np.hypot(*(c - c2)) > r + r2 + 0.1 for c2, r2 in circles):
            circles.append((c, r))
    islands = []
    for c, r in circles:
        a = np.linspace(0, 2 * np.pi, 48, endpoint=False)
        islands.append(c + r * np.column_stack([np.cos(a), np.sin(a)]))
        if r > 3:  # a hole in the island, with an island in it: nested even-odd
            islands.append(c + 0.6 * r * np.column_stack([np.cos(a), -np.sin(a)]))
            islands.append(c + 0.3 * r * np.column_stack([np.cos(a), np.sin(a)]))
    loops = outlines.region_difference([box], islands)
    want = Polygon(box).difference(_even_odd_area(islands))
    got = _even_odd_area(loops)
    assert abs(got.area - want.area) <= 1e-9 * Polygon(box).area
    assert got.symmetric_difference(want).area <= 1e-9 * Polygon(box).area


def test_region_difference_where_an_island_touches_the_boundary():
    from shapely.geometry import Polygon

    from intaglio.cam import outlines

    box = np.array([[0.0, 0.0], [30.0, 0.0], [30.0, 20.0], [0.0, 20.0]])
    on_edge = np.array([[10.0, -5.0], [15.0, 0.0], [20.0, -5.0], [20.0, 5.0], [10.0, 5.0]])  # a vertex on y = 0
    along = np.array([[25.0, 10.0], [30.0, 10.0], [30.0, 15.0], [25.0, 15.0]])  # an edge along x = 30
    loops = outlines.region_difference([box], [on_edge, along])
    want = Polygon(box).difference(Polygon(on_edge)).difference(Polygon(along))
    assert abs(_even_odd_area(loops).area - want.area) < 1e-4  # the boundary moves by a few nanometres


@pytest.mark.parametrize("closed", [True, False])
def test_ramp_along_a_pass_stays_on_it_and_ends_at_its_start(closed):
    path = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 1.0], [0.0, 1.0]])
    if closed:
        path = np.vstack([path, path[:1]])
    ramp = roughing.ramp_along(path, -1.0, -3.0, 3.0)
    assert np.allclose(ramp[-1], [0.0, 0.0, -3.0]) and np.isclose(ramp[0, 2], -1.0)
    step = np.hypot(*np.diff(ramp[:, :2], axis=0).T)
    dz = -np.diff(ramp[:, 2])
    assert (dz >= -1e-12).all() and (dz <= step * math.tan(math.radians(3.0)) + 1e-9).all()
    # every ramp point lies on the pass
    from shapely.geometry import LineString, Point
    line = LineString(path)
    assert max(line.distance(Point(p)) for p in ramp[:, :2]) < 1e-9


def test_helix_fits_its_radius_and_climbs():
    h = roughing.helix(np.array([5.0, 5.0]), 1.5, 0.2, -2.0, 3.0, 0.01, climb=True)
    r = np.hypot(h[:-1, 0] - 5.0, h[:-1, 1] - 5.0)
    assert np.allclose(r, 1.5) and np.allclose(h[-1], [5.0, 5.0, -2.0])
    turn = np.cross(h[1:-1, :2] - h[:-2, :2], h[2:, :2] - h[1:-1, :2])
    assert (turn > 0).all()  # counter-clockwise: the uncut material outside on the right
    step = np.hypot(*np.diff(h[:-1, :2], axis=0).T)
    assert (-np.diff(h[:-1, 2]) <= step * math.tan(math.radians(3.0)) + 1e-9).all()
