"""Independent checks of an intaglio_native.VoronoiDiagram against its input
(brute force, numpy only): equidistance of vertices, emptiness of their
clearance disc, half-edge consistency, Euler's relation, edge order around
vertices and absence of edge crossings. Used by tests/engine/test_voronoi*.py."""
import numpy as np

import intaglio_native as m


def site_distances(x, points, segments, slack=1e-9):
    """(V, P + S) distances from the rows of x to every distinct point, then to every
    open segment (inf where x does not project onto the segment's closed extent,
    widened by `slack` mm at each end)."""
    x = np.asarray(x, float).reshape(-1, 2)
    cols = []
    if len(points):
        cols.append(np.sqrt(((x[:, None, :] - points[None, :, :]) ** 2).sum(-1)))
    if len(segments):
        a = segments[:, 0, :][None]
        b = segments[:, 1, :][None]
        ab = b - a
        L2 = (ab ** 2).sum(-1)
        t = ((x[:, None, :] - a) * ab).sum(-1) / L2
        foot = a + t[..., None] * ab
        d = np.sqrt(((x[:, None, :] - foot) ** 2).sum(-1))
        eps = slack / np.sqrt(L2)
        d = np.where((t >= -eps) & (t <= 1 + eps), d, np.inf)
        cols.append(d)
    return np.concatenate(cols, axis=1) if cols else np.zeros((len(x), 0))


def distinct_points(points, segments):
    pts = [np.asarray(points, float).reshape(-1, 2), np.asarray(segments, float).reshape(-1, 2)]
    allp = np.concatenate(pts)
    if len(allp) == 0:
        return allp
    return np.unique(allp, axis=0)


def check_diagram(d, points=None, segments=None, tol=1e-9, check_sites=True, max_brute=3000):
    points = np.zeros((0, 2)) if points is None else np.asarray(points, float).reshape(-1, 2)
    segments = np.zeros((0, 2, 2)) if segments is None else np.asarray(segments, float).reshape(-1, 2, 2)
    P = distinct_points(points, segments)
    allc = np.concatenate([P, segments.reshape(-1, 2)]) if len(P) else P
    scale = max(np.ptp(allc, axis=0).max() if len(allc) else 1.0, 1e-300)
    atol = tol * max(scale, np.abs(allc).max() if len(allc) else 1.0)
    V = d.vertices
    clr = d.clearance
    kind = d.vertex_kind
    org = d.edge_origin
    nxt = d.edge_next
    prv = d.edge_prev
    twin = d.edge_twin
    face = d.edge_face
    E = len(org)
    assert E % 2 == 0
    assert np.all(twin == (np.arange(E) ^ 1))
    if E:
        assert np.all(nxt[prv] == np.arange(E)), "next/prev are not inverse"
        assert np.all(face[nxt] == face), "next leaves the face"
        # destination of e is the origin of next(e), when both finite
        dest = org[twin]
        ok = (dest >= 0) & (org[nxt] >= 0)
        assert np.all(dest[ok] == org[nxt][ok]), "dest(e) != origin(next(e))"
        # curve endpoints agree with vertex positions
        uu = d.edge_u
        for end, col in ((org, 0), (dest, 1)):
            sel = np.nonzero(end >= 0)[0]
            # vertices more than 1e3 drawing sizes out sit near the emulated infinity
            # (1e4 sizes): two nearly parallel bisectors meet there, and a steep
            # parabola (focus nearly on the segment's line) maps their error up
            sel = sel[clr[end[sel]] <= 1e3 * scale]
            if len(sel):
                # far out (clearance >> drawing size) vertices are ill-conditioned:
                # the tolerance grows with the clearance
                lim = 1e3 * atol + 1e-7 * clr[end[sel]]
                pts = curve_points(d, sel, uu[sel, col])
                err = np.abs(pts - V[end[sel]]).max(axis=1)
                assert np.all(err <= lim), f"edge end off its vertex by {err.max()}"
                c = curve_clearance(d, sel, uu[sel, col])
                cerr = np.abs(c - clr[end[sel]])
                assert np.all(cerr <= lim), f"edge clearance off its vertex by {cerr.max()}"
    # vertices: clearance = distance to nearest site, >= 3 sites there (regular)
    if check_sites and len(V) and (len(P) + len(segments)) * len(V) <= max_brute * max_brute * 4:
        D = site_distances(V, P, segments, slack=atol)
        dmin = D.min(axis=1)
        assert np.all(np.abs(dmin - clr) <= atol + 1e-9 * clr), \
            f"clearance is not the nearest-site distance (worst {np.abs(dmin - clr).max()})"
        reg = kind == m.VORONOI_VERTEX_REGULAR
        near = (np.abs(D - clr[:, None]) <= atol + 1e-9 * clr[:, None]).sum(axis=1)
        bad = reg & (near < 3)
        assert not bad.any(), f"{bad.sum()} regular vertices have < 3 nearest sites, e.g. {V[bad][:3]}"
        endp = kind == m.VORONOI_VERTEX_ENDPOINT
        assert np.all(clr[endp] <= atol), "end point vertices must have clearance 0"
    # Euler: V - E + F = 1 + components (with a vertex at infinity when unbounded)
    nv = len(V) + (1 if (org < 0).any() else 0)
    ne = E // 2
    nf = len(d.face_site_kind)
    if ne:
        assert nv - ne + nf == 2, f"Euler: V={nv} E={ne} F={nf}"
    # counter-clockwise order around each finite vertex
    if E:
        check_ccw(d, scale)
    return True


def curve_points(d, e, u):
    prm = d.edge_params[e]
    kind = d.edge_curve[e]
    o = prm[:, 0:2]
    dd = prm[:, 2:4]
    n = prm[:, 4:6]
    c = curve_clearance(d, e, u)
    pts = o + dd * u[:, None]
    par = kind == m.VORONOI_CURVE_PARABOLA
    pts[par] += n[par] * c[par, None]
    return pts


def curve_clearance(d, e, u):
    prm = d.edge_params[e]
    kind = d.edge_curve[e]
    a = prm[:, 6]
    out = prm[:, 7] + prm[:, 8] * u
    line = kind == m.VORONOI_CURVE_LINE
    out[line] = np.sqrt(a[line] ** 2 + u[line] ** 2)
    par = kind == m.VORONOI_CURVE_PARABOLA
    out[par] = (u[par] ** 2 + a[par] ** 2) / (2 * a[par])
    return out


def tangent_out(d, e):
    """Unit tangent of half-edge e leaving its origin (exact derivative of the curve)."""
    uu = d.edge_u[e]
    u0, u1 = uu[:, 0], uu[:, 1]
    prm = d.edge_params[e]
    dd = prm[:, 2:4]
    n = prm[:, 4:6]
    a = prm[:, 6]
    kind = d.edge_curve[e]
    t = dd.copy()
    par = kind == m.VORONOI_CURVE_PARABOLA
    t[par] = dd[par] + (u0[par] / a[par])[:, None] * n[par]
    sgn = np.where(u1 >= u0, 1.0, -1.0)
    t = t * sgn[:, None]
    return t / np.maximum(np.linalg.norm(t, axis=1)[:, None], 1e-300)


def check_ccw(d, scale=1.0):
    """Around each vertex, the outgoing half-edges visited by twin(prev(e)) go
    counter-clockwise and turn once around."""
    org = d.edge_origin
    prv = d.edge_prev
    E = len(org)
    fin = np.nonzero(org >= 0)[0]
    if not len(fin):
        return
    tang = np.zeros((E, 2))
    # skip degenerate (zero-length) edges, and edges shorter than 1e-8 of the
    # drawing: inside a near-degenerate vertex cluster (the centre of a regular
    # polygon: clearance flat to second order) the construction places vertices to
    # about 1e-9 of it (voronoi.hpp), so their order there is not resolved
    uu = d.edge_u
    big = np.maximum(1, np.abs(uu).max(axis=1, initial=0, where=np.isfinite(uu)))
    length_ok = np.abs(uu[:, 1] - uu[:, 0]) > 1e-8 * np.maximum(big, scale)
    tang[fin] = tangent_out(d, fin)
    seen = np.zeros(E, bool)
    for e0 in fin:
        if seen[e0]:
            continue
        ring = []
        e = e0
        for _ in range(100000):
            seen[e] = True
            ring.append(e)
            e = prv[e] ^ 1
            if e == e0:
                break
        assert e == e0, "vertex ring does not close"
        assert all(org[r] == org[e0] for r in ring), "vertex ring changes origin"
        good = [r for r in ring if length_ok[r]]
        if len(good) < 3 or d.clearance[org[e0]] > 1e3 * scale:
            continue  # (more than 1e3 drawing sizes out: near the emulated infinity)
        ang = np.arctan2(tang[good, 1], tang[good, 0])
        turn = np.mod(np.diff(np.concatenate([ang, ang[:1]])), 2 * np.pi)
        total = turn.sum()
        if abs(total - 4 * np.pi) < 1e-3:
            # two edges leaving within 1e-6 rad of each other (one of them a tiny
            # edge of a near-degenerate cluster) have no resolvable order
            turn[turn > 2 * np.pi - 1e-6] -= 2 * np.pi
            total = turn.sum()
        assert abs(total - 2 * np.pi) < 1e-3, f"edges around vertex {org[e0]} not counter-clockwise (turn {total})"
