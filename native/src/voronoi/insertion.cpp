// Inserting a site: the conflict region found (conflict.cpp) is replaced by
// the new site's face. Also the start (three far sites emulating infinity),
// the apex split at the end and the output arrays.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "voronoi/builder.hpp"

namespace intaglio::voronoi::build {

namespace {
// the three far sites sit at an angle no input is likely to align with
constexpr double kFarAngle = 1.2345678901234567;
}  // namespace

// storage for the diagram of n_points point sites and n_segments segments
// (about what random inputs use at the peak), so the arrays rarely move
void Builder::reserve(std::size_t n_points, std::size_t n_segments) {
    std::size_t nv = 4 * n_points + 2 * n_segments + 16, npairs = 5 * n_points + 2 * n_segments + 16;
    verts.reserve(nv);
    edges.reserve(2 * npairs);
    faces.reserve(n_points + n_segments + 3);
    face_mark.reserve(n_points + n_segments + 3);
    face_runs.reserve(n_points + n_segments + 3);
}

int Builder::new_vertex(Vec2 p, double clearance, std::int8_t kind) {
    int v;
    if (!free_verts.empty()) {
        v = free_verts.back();
        free_verts.pop_back();
    } else {
        v = int(verts.size());
        verts.emplace_back();
    }
    Vertex& x = verts[v];
    x = Vertex{};
    x.p = p;
    x.clearance = clearance;
    x.kind = kind;
    return v;
}

int Builder::new_pair() {
    int h;
    if (!free_pairs.empty()) {
        h = free_pairs.back();
        free_pairs.pop_back();
    } else {
        h = edges.add_pair();
    }
    edges[h] = HalfEdge{};
    edges[h ^ 1] = HalfEdge{};
    return h;
}

int Builder::new_face(int site) {
    faces.push_back(Face{site, -1, sites[site].kind});
    face_mark.push_back(0);
    face_runs.push_back(0);
    sites[site].face = int(faces.size()) - 1;
    return int(faces.size()) - 1;
}

// the diagram of three far sites at distance radius around center: one vertex
// and three edges to the vertex at infinity
void Builder::init(Vec2 center, double radius) {
    for (int k = 0; k < 3; ++k) {
        double th = kFarAngle + (120.0 * k) * std::numbers::pi / 180.0;
        Site s;
        s.kind = SK_FAR;
        s.a = center + Vec2(std::cos(th), std::sin(th)) * radius;
        sites.push_back(s);
    }
    for (int k = 0; k < 3; ++k) new_face(k);
    int v0 = new_vertex(center, radius, VK_REGULAR);
    vertex_at_infinity = new_vertex(Vec2(NAN, NAN), INF, VK_INFINITY);
    int out[3], in[3];
    for (int k = 0; k < 3; ++k) {
        int h = new_pair();
        out[k] = h;
        in[k] = h ^ 1;
        int a = k, b = (k + 1) % 3;
        Curve c = make_curve(a, b, center);
        edges.curve(h) = c;
        double th = kFarAngle + (60.0 + 120.0 * k) * std::numbers::pi / 180.0;
        Vec2 dir(std::cos(th), std::sin(th));
        edges[h].origin = v0;
        edges[h].u = param_of(c, center);
        edges[h].face = b;
        edges[h ^ 1].origin = vertex_at_infinity;
        edges[h ^ 1].u = dot(dir, c.d) > 0 ? INF : -INF;
        edges[h ^ 1].face = a;
    }
    for (int k = 0; k < 3; ++k) {
        int j = (k + 1) % 3;
        edges[out[k]].next = in[j];
        edges[in[j]].prev = out[k];
        edges[in[j]].next = out[k];
        edges[out[k]].prev = in[j];
        faces[j].edge = out[k];
    }
    verts[v0].edge = out[0];
    verts[vertex_at_infinity].edge = in[0];
}

// ---------------------------------------------------------------- the new face
// removed edges (both ends in the region or at a pin through a conflict edge),
// cut edges (one end) and the exits at pinned end points (the edge arriving
// intact before an edge in conflict)
void Builder::collect_cuts() {
    for (int v : region) {
        int h0 = verts[v].edge, h = h0;
        do {
            int u = dest(h);
            if (dest_in_region(h) || (pin_index(u) >= 0 && edge_in_conflict(h))) {
                if (!pair_removed(h)) {
                    mark_removed(h);
                    removed.push_back(h);
                }
            } else {
                cuts.push_back(h);
            }
            h = ccw_out(h);
        } while (h != h0);
    }
    for (int k = 0; k < 2; ++k) {
        if (!pins[k].active || pins[k].fresh) continue;
        int p = pins[k].vertex, h0 = verts[p].edge, h = h0;
        do {
            if (edge_in_conflict(h) && !dest_in_region(h)) cuts.push_back(h);
            h = ccw_out(h);
        } while (h != h0);
    }
    for (int k = 0; k < 2; ++k) {
        if (!pins[k].active || pins[k].fresh) continue;
        int p = pins[k].vertex, h0 = verts[p].edge, h = h0;
        do {
            int h2 = ccw_out(h);
            if (edge_in_conflict(h) && !edge_in_conflict(h2)) exits.push_back(edges[h].prev);
            h = h2;
        } while (h != h0);
    }
}

// new vertices on the cut edges (all solved before any is placed)
void Builder::place_cut_vertices(const Site& s) {
    cut_params.resize(cuts.size());
    for (std::size_t i = 0; i < cuts.size(); ++i) {
        int h = cuts[i];
        cut_params[i] = {h, solve_on_edge(h, s)};
        ++stats.cut_edges;
    }
    for (auto& [h, u] : cut_params) {
        const Curve& c = edges.curve(h);
        int x = new_vertex(curve_point(c, u), curve_clearance(c, u), VK_REGULAR);
        edges[h].origin = x;
        edges[h].u = u;
        verts[x].edge = h;
        exits.push_back(h ^ 1);
    }
}

// each exit opens a gap in its face that the next surviving half-edge closes
// (and asks the cache for the face's site, which close_gap reads: the
// misses of all the gaps overlap)
void Builder::find_gaps() {
    for (int ex : exits) {
        int n = edges[ex].next, guard = 0, via = -1;
        const Face& fc = faces[edges[ex].face];
        int fsite = fc.site;
#if defined(__GNUC__) || defined(__clang__)
        __builtin_prefetch(&sites[fsite]);
        __builtin_prefetch(reinterpret_cast<const char*>(&sites[fsite]) + 64);
#endif
        while (pair_removed(n)) {
            // a segment's face keeps its pinned end point even when the edges on
            // both sides of it go (a collinear continuation)
            int o = dest(n);
            if (fc.kind == SK_SEGMENT && pin_index(o) >= 0) {
                int ps = pins[pin_index(o)].site;
                if (sites[fsite].pa == ps || sites[fsite].pb == ps) via = o;
            }
            n = edges[n].next;
            if (++guard > 10000000) internal("gap walk does not end");
        }
        if (via >= 0 && (edges[n].origin == via || dest(ex) == via)) via = -1;
        gaps.push_back({edges[ex].face, ex, n, via});
    }
}

// a fresh end point goes into the gap of its face that straddles the segment
void Builder::choose_fresh_gaps(int si, int (&fresh_gap)[2]) const {
    const Site& s = sites[si];
    for (int k = 0; k < 2; ++k) {
        if (!pins[k].active || !pins[k].fresh) continue;
        int f = sites[pins[k].site].face;
        Vec2 pp = sites[pins[k].site].a;
        double best = INF;
        for (std::size_t g = 0; g < gaps.size(); ++g) {
            if (gaps[g].face != f) continue;
            Vec2 A = verts[dest(gaps[g].exit)].p, Bp = verts[edges[gaps[g].entry].origin].p;
            double sa = dot(A - pp, s.n), sb = dot(Bp - pp, s.n);
            double score = (sa * sb < 0 ? 0 : 1e300) + norm(A - pp) + norm(Bp - pp);
            if (score < best) {
                best = score;
                fresh_gap[k] = int(g);
            }
        }
        if (fresh_gap[k] < 0) internal("no gap for the fresh end point of site " + std::to_string(si));
    }
}

// closes gap g of an old face with the new edge(s) to face fn: one bisector,
// or two through an end point (fresh pin fresh_k >= 0 gets its vertex now)
void Builder::close_gap(const Gap& g, int fn, int si, int fresh_k) {
    int f = g.face, ex = g.exit, en = g.entry;
    int A = dest(ex), B = edges[en].origin;
    int fsite = faces[f].site;
    if (fresh_k >= 0 || g.via >= 0) {
        int P;
        if (fresh_k >= 0) {
            P = new_vertex(sites[fsite].a, 0.0, VK_END);
            pins[fresh_k].vertex = P;
            sites[fsite].end_vertex = P;
        } else {
            P = g.via;
        }
        int n1 = new_pair(), n2 = new_pair();
        edges.curve(n1) = make_curve(fsite, si, verts[A].p);
        edges.curve(n2) = make_curve(fsite, si, verts[B].p);
        edges[n1] = HalfEdge{A, n2, ex, f, param_of(edges.curve(n1), verts[A].p)};
        edges[n1 ^ 1] = HalfEdge{P, -1, n2 ^ 1, fn, param_of(edges.curve(n1), verts[P].p)};
        edges[n2] = HalfEdge{P, en, n1, f, param_of(edges.curve(n2), verts[P].p)};
        edges[n2 ^ 1] = HalfEdge{B, n1 ^ 1, -1, fn, param_of(edges.curve(n2), verts[B].p)};
        edges[ex].next = n1;
        edges[en].prev = n2;
        faces[f].edge = n1;
        verts[P].edge = n2;
        verts[P].new_face_edge = n1 ^ 1;
        verts[B].new_face_edge = n2 ^ 1;
        new_edges.push_back(n1 ^ 1);
        new_edges.push_back(n2 ^ 1);
    } else {
        int n = new_pair();
        Vec2 hint = verts[A].clearance >= verts[B].clearance ? verts[A].p : verts[B].p;
        edges.curve(n) = make_curve(fsite, si, hint);
        const Curve& c = edges.curve(n);
        edges[n] = HalfEdge{A, en, ex, f, param_of(c, verts[A].p)};
        edges[n ^ 1] = HalfEdge{B, -1, -1, fn, param_of(c, verts[B].p)};
        edges[ex].next = n;
        edges[en].prev = n;
        faces[f].edge = n;
        verts[B].new_face_edge = n ^ 1;
        new_edges.push_back(n ^ 1);
    }
}

// links the new face's half-edges into one cycle and repairs the vertex edges
// of the pinned end points
void Builder::link_new_face(int si, int fn) {
    if (new_edges.empty()) internal("new site has an empty face");
    for (int t : new_edges) {
        if (edges[t].next >= 0) continue;  // inside the fresh end point chain
        int nx = verts[dest(t)].new_face_edge;
        edges[t].next = nx;
        edges[nx].prev = t;
    }
    faces[fn].edge = new_edges[0];
    std::size_t cnt = 0;
    int h = new_edges[0];
    do {
        ++cnt;
        h = edges[h].next;
    } while (h != new_edges[0] && cnt <= new_edges.size());
    if (cnt != new_edges.size())
        internal("new face of site " + std::to_string(si) + " is not one cycle (" + std::to_string(cnt) + " of " +
                 std::to_string(new_edges.size()) + ")");
    for (int k = 0; k < 2; ++k)
        if (pins[k].active && !pins[k].fresh) verts[pins[k].vertex].edge = verts[pins[k].vertex].new_face_edge;
    for (auto& g : gaps)
        if (g.via >= 0) verts[g.via].edge = edges[g.exit].next ^ 1;  // p -> A in the new face
    // a pinned end point must still have a live edge out of it (the new face's
    // boundary passes through it); when no gap ended there, take it from the face
    for (int k = 0; k < 2; ++k) {
        if (!pins[k].active || pins[k].fresh) continue;
        int p = pins[k].vertex, he = verts[p].edge;
        if (he >= 0 && edges[he].origin == p && !pair_removed(he) && edges[he].face >= 0) continue;
        int found = -1;
        for (int t : new_edges) {
            if (edges[t].origin == p) found = t;
            else if (edges[t ^ 1].origin == p) found = t ^ 1;
            if (found >= 0) break;
        }
        if (found < 0) internal("end point of segment " + std::to_string(si) + " lost its edges");
        verts[p].edge = found;
    }
}

// frees the region: faces left without a boundary vanish, removed edges and
// region vertices go to the free lists, temporary splits are joined again
void Builder::retire_region() {
    for (int h : removed) {
        for (int hh : {h, h ^ 1}) {
            int f = edges[hh].face;
            if (f >= 0 && faces[f].edge >= 0 && pair_removed(faces[f].edge)) {
                faces[f].edge = -1;
                sites[faces[f].site].face = -1;
            }
        }
    }
    for (int h : removed) {
        edges[h].face = edges[h ^ 1].face = -1;
        edges[h].origin = edges[h ^ 1].origin = -1;
        free_pairs.push_back(h & ~1);
    }
    for (int v : region) {
        verts[v].kind = VK_DEAD;
        free_verts.push_back(v);
    }
    stats.region_vertices += region.size();
    stats.largest_region = std::max(stats.largest_region, region.size());
    for (int x : splits)
        if (verts[x].kind == VK_SPLIT) unsplit(x);
    splits.clear();
}

// replaces the conflict region (region + pins) by the new face of site si
void Builder::rebuild(int si) {
    removed.clear();
    cuts.clear();
    new_edges.clear();
    gaps.clear();
    exits.clear();
    collect_cuts();
    place_cut_vertices(sites[si]);
    find_gaps();
    int fresh_gap[2] = {-1, -1};
    choose_fresh_gaps(si, fresh_gap);
    int fn = new_face(si);
    for (std::size_t g = 0; g < gaps.size(); ++g) {
        int fk = fresh_gap[0] == int(g) ? 0 : (fresh_gap[1] == int(g) ? 1 : -1);
        close_gap(gaps[g], fn, si, fk);
    }
    link_new_face(si, fn);
    retire_region();
}

// ---------------------------------------------------------------- points
// the point site nearest q, walking from start over neighbouring faces
int Builder::walk_nearest(Vec2 q, int start) {
    int c = start;
    double bd = norm2(q - sites[c].a);
    for (int guard = 0; guard < 10000000; ++guard) {
        int best = c;
        int f = sites[c].face;
        int h0 = faces[f].edge, h = h0;
        do {
            int o = faces[edges[h ^ 1].face].site;
            double d = norm2(q - sites[o].a);
            if (d < bd) {
                bd = d;
                best = o;
            }
            h = edges[h].next;
        } while (h != h0);
        if (best == c) return c;
        c = best;
        ++stats.walk_steps;
    }
    return c;
}

void Builder::insert_point(int si) {
    ++epoch;
    segment_mode = false;
    current_site = si;
    pins[0] = pins[1] = EndPin{};
    Vec2 q = sites[si].a;
    int nb = walk_nearest(q, last_point);
    seeds.clear();
    int f = sites[nb].face, h0 = faces[f].edge, h = h0;
    do {
        int v = edges[h].origin;
        if (verts[v].kind == VK_REGULAR) seeds.push_back({margin(v, sites[si]), v});
        h = edges[h].next;
    } while (h != h0);
    grow(si);
    rebuild(si);
    last_point = si;
}

// ---------------------------------------------------------------- segments
// angular order of segment directions around point site p
bool Builder::ccw_less(Vec2 p, Vec2 u, Vec2 v) const {
    auto half = [&](Vec2 w) { return (w.y > p.y || (w.y == p.y && w.x > p.x)) ? 0 : 1; };
    int hu = half(u), hv = half(v);
    if (hu != hv) return hu < hv;
    return orient2d(p, u, v) > 0;
}

// Sets up pin k of segment si and its seeds: a fresh end point seeds from its
// face; at an end point with segments the exact turn of the new segment
// between its neighbours decides which edges out of it are in conflict.
// Returns where si goes in the end point's counter-clockwise segment list.
int Builder::seed_at_end_point(int k, int si) {
    const Site& s = sites[si];
    int e = k == 0 ? s.pa : s.pb;
    EndPin& pn = pins[k];
    pn = EndPin{e, sites[e].end_vertex, sites[e].end_vertex < 0, true, false};
    Vec2 p = sites[e].a;
    Vec2 end_s = other_end(si, e);
    const auto& inc = segments_at[e];
    int m = int(inc.size());
    int pos = 0;
    while (pos < m && ccw_less(p, other_end(inc[pos], e), end_s)) ++pos;
    if (pn.fresh) {
        int f = sites[e].face;
        if (f < 0) internal("end point without a face");
        int h0 = faces[f].edge, h = h0;
        do {
            int v = edges[h].origin;
            if (verts[v].kind == VK_REGULAR) seeds.push_back({margin(v, s), v});
            h = edges[h].next;
        } while (h != h0);
        return pos;
    }
    seed_end_point_edges(k, si, pos);
    seed_vanishing_face(k, si);
    return pos;
}

// the edges out of old end point pin k that segment si (inserted at position
// pos among its segments) puts in conflict, and their far ends as seeds
void Builder::seed_end_point_edges(int k, int si, int pos) {
    const Site& s = sites[si];
    const EndPin& pn = pins[k];
    int e = pn.site;
    Vec2 p = sites[e].a;
    Vec2 dir_s = k == 0 ? s.d : -s.d;
    Vec2 end_s = other_end(si, e);
    const auto& inc = segments_at[e];
    int m = int(inc.size());
    int si_ = inc[(pos - 1 + m) % m], sj = inc[pos % m];
    Vec2 ei = other_end(si_, e), ej = other_end(sj, e);
    int fi = sites[si_].face, fj = sites[sj].face;
    int ha = -1;
    int h0 = verts[pn.vertex].edge, h = h0;
    do {
        if (edges[h ^ 1].face == fi) ha = h;
        h = ccw_out(h);
    } while (h != h0);
    if (ha < 0) internal("segment face missing at an end point");
    bool le180 = si_ != sj && turn(p, ei, ej) >= 0;
    int ic[2], nic = 0;
    if (le180) {
        if (edges[ha].face != fj) internal("end point bisector mismatch");
        ic[nic++] = ha;
    } else {
        int hb = ccw_out(ha);
        if (edges[hb].face != fj) internal("end point separator mismatch");
        if (turn(p, ei, end_s) >= 0) ic[nic++] = ha;
        if (turn(p, end_s, ej) >= 0) ic[nic++] = hb;
        if (nic == 0) internal("no end point edge in conflict");
    }
    if (tracing()) trace_end_point(k, p, end_s, le180, std::size_t(nic));
    for (int i = 0; i < nic; ++i) {
        int hc = ic[i];
        mark_in_conflict(hc);
        int w = dest(hc);
        if (verts[w].kind != VK_REGULAR) continue;
        double hw = margin(w, s);
        Vec2 r = verts[w].p - p;
        double t = dot(r, dir_s);
        if (tracing()) note("   end point edge %d to %d: margin %g along %.6g\n", hc, w, hw, t);
        // the far end of a conflict edge within the segment's slab is in
        if (hw >= 0 && t > -(1e-9 * norm(r) + 1e-12 * scale) && t < s.len) {
            hw = -1e-300;
            verts[w].margin = hw;
        }
        seeds.push_back({hw, w});
    }
}

// A collinear continuation of a segment already at pin k: the pin's own face
// lies wholly in the closed slab of s (beyond the old segment's end), so it
// vanishes. Its vertices on the perpendicular through p are exactly undecided
// (rounding puts them on either side): decide them in.
void Builder::seed_vanishing_face(int k, int si) {
    const Site& s = sites[si];
    int e = pins[k].site;
    Vec2 p = sites[e].a;
    Vec2 end_s = other_end(si, e);
    bool continues = false;
    for (int g : segments_at[e])
        if (turn(p, other_end(g, e), end_s) == 0) continues = true;
    int pf = sites[e].face;
    if (!continues || pf < 0) return;
    vanish_face[k] = pf;
    int g0 = faces[pf].edge, g = g0;
    do {
        int w = edges[g].origin;
        if (verts[w].kind == VK_REGULAR && margin(w, s) >= 0) {
            verts[w].margin = -1e-300;
            seeds.push_back({-1e-300, w});
        }
        g = edges[g].next;
    } while (g != g0);
}

// After the growth: an old end point the region did not reach joins through
// undecided (near-degenerate) vertices, or else through the far ends of its
// edges in conflict; a fresh end point's face must be in conflict.
void Builder::join_pins(int si) {
    for (int k = 0; k < 2; ++k) {
        if (pins[k].fresh || pins[k].joined) continue;
        for (double relax : {1e-12, 1e-9, 1e-7}) {
            if (pins[k].joined) break;
            grow_from(0, relax);
        }
    }
    for (int k = 0; k < 2; ++k) {
        if (pins[k].fresh || pins[k].joined) continue;
        int p_v = pins[k].vertex, h0 = verts[p_v].edge, h = h0;
        do {
            int w = dest(h);
            if (edge_in_conflict(h) && !in_region(w) && verts[w].kind == VK_REGULAR && try_add(w)) {
                std::size_t done = region.size() - 1;
                grow_from(done);
                break;
            }
            h = ccw_out(h);
        } while (h != h0);
        if (!pins[k].joined) internal("end point of segment " + std::to_string(si) + " is not reached by its conflict tree");
    }
    for (int k = 0; k < 2; ++k)
        if (pins[k].fresh) {
            int f = sites[pins[k].site].face;
            bool any = false;
            int h0 = faces[f].edge, h = h0;
            do {
                if (in_region(edges[h].origin)) any = true;
                h = edges[h].next;
            } while (h != h0);
            if (!any) internal("end point face of segment " + std::to_string(si) + " not in conflict");
        }
}

void Builder::insert_segment(int si) {
    ++epoch;
    segment_mode = true;
    current_site = si;
    seeds.clear();
    vanish_face[0] = vanish_face[1] = -1;
    int pos_at[2];
    for (int k = 0; k < 2; ++k) pos_at[k] = seed_at_end_point(k, si);
    grow(si);
    if (tracing()) trace_pins();
    join_pins(si);
    rebuild(si);
    for (int k = 0; k < 2; ++k) {
        auto& inc = segments_at[pins[k].site];
        inc.insert(inc.begin() + pos_at[k], si);
    }
}

// ---------------------------------------------------------------- finishing
// splits every parabola or point-point bisector edge at its clearance minimum
// (u = 0) when that lies inside it, so every edge is monotone in clearance
void Builder::split_apexes() {
    std::size_t npairs = edges.size() / 2;
    for (std::size_t k = 0; k < npairs; ++k) {
        int h = int(2 * k);
        if (edges[h].face < 0) continue;
        const Curve& c = edges.curve(2 * k);
        if (c.kind == CURVE_LINEAR) continue;
        double u0 = edges[h].u, u1 = edges[h ^ 1].u;
        double lo = std::min(u0, u1), hi = std::max(u0, u1);
        double tol = 1e-12 * std::max(scale, c.a);
        if (!(lo < -tol && hi > tol)) continue;
        split_edge(h, 0.0, VK_APEX);
    }
}

}  // namespace intaglio::voronoi::build
