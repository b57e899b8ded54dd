// The conflict region of a new site: the old vertices it removes. The region
// grows from a seed, nearest conflict first, and a vertex joins only when the
// region stays a tree (for points also: every face keeps one contiguous run of
// region vertices; for segments an edge whose middle is not in conflict gets a
// temporary split vertex), so the rebuilt graph is a valid planar map whatever
// the rounding does.
#include <algorithm>
#include <cmath>
#include <functional>

#include "voronoi/builder.hpp"

namespace intaglio::voronoi::build {

// the growth queue: a binary min-heap of (margin, vertex), most negative first,
// kept in the builder so its storage is reused by every insertion
void Builder::queue_push(double m, int v) {
    queue.push_back({m, v});
    std::push_heap(queue.begin(), queue.end(), std::greater<std::pair<double, int>>());
}
std::pair<double, int> Builder::queue_pop() {
    std::pop_heap(queue.begin(), queue.end(), std::greater<std::pair<double, int>>());
    auto top = queue.back();
    queue.pop_back();
    return top;
}

// Asks the cache for the other edges at the destination of h (a queued vertex
// whose rotation try_add walks next), while the growth does other work.
void Builder::prefetch_edges_at(int h) const {
#if defined(__GNUC__) || defined(__clang__)
    __builtin_prefetch(&edges[edges[h].next & ~1]);
    __builtin_prefetch(&edges[edges[h ^ 1].prev & ~1]);
#else
    (void)h;
#endif
}

// Asks the cache for the neighbours of queued vertex v (their lines are the
// misses of the next try_add), while the vertex before it is decided.
void Builder::prefetch_neighbours(int v) const {
#if defined(__GNUC__) || defined(__clang__)
    int h0 = verts[v].edge, h = h0;
    for (int k = 0; k < 8; ++k) {
        __builtin_prefetch(&verts[dest(h)]);
        h = ccw_out(h);
        if (h == h0) break;
    }
#else
    (void)v;
#endif
}

// Distance from vertex v to site s minus v's clearance (< 0: in conflict),
// cached for the insertion.
double Builder::margin(int v, const Site& s) {
    Vertex& x = verts[v];
    if (x.margin_epoch == epoch) return x.margin;
    x.margin = x.kind == VK_REGULAR ? site_distance(s, x.p) - x.clearance : INF;
    x.margin_epoch = epoch;
    return x.margin;
}

// margin with a segment's slab widened by tol: a vertex just outside it by
// rounding (its position is only as good as the near-degenerate solve that
// placed it) is undecided, not out of conflict
double Builder::margin_relaxed(int v, const Site& s, double tol) {
    if (s.kind != SK_SEGMENT) return margin(v, s);
    Vec2 w = verts[v].p - s.a;
    double t = dot(w, s.d);
    if (!(t > -tol && t < s.len + tol)) return INF;
    return std::fabs(dot(w, s.n)) - verts[v].clearance;
}

int Builder::pin_index(int v) const {
    for (int k = 0; k < 2; ++k)
        if (pins[k].active && !pins[k].fresh && pins[k].vertex == v) return k;
    return -1;
}

void Builder::touch_face(int f) {
    if (face_mark[f] != epoch) {
        face_mark[f] = epoch;
        face_runs[f] = 0;
    }
}

// may face f lose its whole boundary? Only the face of an old end point of the
// segment being inserted (its collinear continuation)
bool Builder::vanish_ok(int f) const {
    int st = faces[f].site;
    for (int k = 0; k < 2; ++k)
        if (pins[k].active && !pins[k].fresh && pins[k].site == st) return true;
    return false;
}

// Is the open edge between its vertices entirely in conflict with segment s?
// If not, returns a parameter in a part that is not (else NaN).
double Builder::edge_gap(int h, const Site& s) {
    const Curve& c = edges.curve(h);
    double lo = std::min(edges[h].u, edges[h ^ 1].u), hi = std::max(edges[h].u, edges[h ^ 1].u);
    if (!std::isfinite(lo) || !std::isfinite(hi)) return NAN;
    if (hi - lo <= 1e-12 * scale) return NAN;  // a (nearly) zero-length edge
    roots.clear();
    conflict_breaks(c, s, lo, hi, roots);
    // roots at the ends and rounding-level excesses are not a gap
    double end_margin = 1e-9 * (hi - lo);
    roots.erase(std::remove_if(roots.begin(), roots.end(),
                               [&](double r) { return r < lo + end_margin || r > hi - end_margin; }),
                roots.end());
    auto significant = [&](double u, double fm) {
        if (!(fm >= 0)) return false;
        if (fm == INF) return true;
        double cl = curve_clearance(c, u);
        // noise of d^2 - c^2: relative to c^2, and absolute from coordinates of size scale
        return fm > 1e-10 * cl * cl + 1e-13 * cl * scale + 1e-24 * scale * scale + 2 * relax_now * cl * (cl + scale);
    };
    if (roots.empty()) {
        double m = 0.5 * (lo + hi);
        return significant(m, conflict_sign(c, s, m, relax_now * scale)) ? m : NAN;
    }
    std::sort(roots.begin(), roots.end());
    double prev = lo, best = NAN, bestf = -INF;
    roots.push_back(hi);
    for (double r : roots) {
        double m = 0.5 * (prev + r);
        double fm = conflict_sign(c, s, m, relax_now * scale);
        if (significant(m, fm) && fm > bestf) {
            bestf = fm;
            best = m;
        }
        prev = r;
    }
    return best;
}

// inserts a degree-2 vertex on the edge of half-edge h at parameter u
int Builder::split_edge(int h, double u, std::int8_t kind) {
    const Curve c = edges.curve(h);
    int t = h ^ 1;
    int B = edges[t].origin;
    int M = new_vertex(curve_point(c, u), curve_clearance(c, u), kind);
    int h2 = new_pair(), t2 = h2 ^ 1;
    edges.curve(h2) = c;
    int hn = edges[h].next, tp = edges[t].prev;
    edges[h2] = HalfEdge{M, hn, h, edges[h].face, u};
    edges[t2] = HalfEdge{B, t, tp, edges[t].face, edges[t].u};
    edges[hn].prev = h2;
    edges[h].next = h2;
    edges[tp].next = t2;
    edges[t].prev = t2;
    edges[t].origin = M;
    edges[t].u = u;
    edges[h2].to_region = edges[h].to_region;  // h2 now ends at h's old destination, h at M (never in a region)
    edges[h].to_region = 0;
    verts[M].edge = h2;
    if (verts[B].edge == t) verts[B].edge = t2;
    return M;
}

// removes a degree-2 vertex, joining its two edges (same curve)
void Builder::unsplit(int x) {
    int b = verts[x].edge;
    int g = ccw_out(b);
    if (ccw_out(g) != b) return;  // not degree 2 any more
    int a = g ^ 1;
    int B = dest(b);
    int bn = edges[b].next, btp = edges[b ^ 1].prev;
    edges[a].next = bn;
    edges[bn].prev = a;
    edges[a ^ 1].origin = B;
    edges[a ^ 1].u = edges[b ^ 1].u;
    edges[a ^ 1].prev = btp;
    edges[btp].next = a ^ 1;
    if (verts[B].edge == (b ^ 1)) verts[B].edge = a ^ 1;
    if (faces[edges[b].face].edge == b) faces[edges[b].face].edge = a;
    if (faces[edges[b ^ 1].face].edge == (b ^ 1)) faces[edges[b ^ 1].face].edge = a ^ 1;
    edges[b].face = edges[b ^ 1].face = -1;
    edges[b].origin = edges[b ^ 1].origin = -1;
    free_pairs.push_back(b & ~1);
    verts[x].kind = VK_DEAD;
    free_verts.push_back(x);
}

// would adding v leave every vertex of face f in the region (or a pin)?
bool Builder::face_all_in(int f, int v) const {
    int h0 = faces[f].edge, h = h0, guard = 0;
    do {
        int u = edges[h].origin;
        int k = pin_index(u);
        if (!(u == v || in_region(u) || k >= 0)) return false;
        h = edges[h].next;
        if (++guard > 1000000) return false;
    } while (h != h0);
    return true;
}

bool Builder::reject(int v, const char* why) {
    reject_reason = why;
    if (tracing()) note("   reject %d: %s\n", v, why);
    return false;
}

// Links of v to the region: tree counts neighbours in it (and pins already
// joined, through an end point edge in conflict); pin[k] counts the edges in
// conflict to pin k while it is not joined yet.
void Builder::count_links(int v, int& tree, int (&pin)[2]) const {
    int h0 = verts[v].edge, h = h0, guard = 0;
    do {
        int u = dest(h);
        if (dest_in_region(h)) {
            ++tree;
        } else {
            int k = pin_index(u);
            if (k >= 0 && edge_in_conflict(h)) {
                if (pins[k].joined) ++tree;
                else ++pin[k];
            }
        }
        h = ccw_out(h);
        if (++guard > 100000) internal("vertex rotation does not close");
    } while (h != h0);
}

// v joins the conflict region; the half-edges into it say so
void Builder::join_region(int v) {
    verts[v].region_epoch = epoch;
    region.push_back(v);
    int h0 = verts[v].edge, h = h0;
    do {
        edges[h ^ 1].to_region = epoch;
        h = ccw_out(h);
    } while (h != h0);
}

bool Builder::try_add(int v) {
    if (in_region(v) || verts[v].kind != VK_REGULAR) {
        reject_reason = "already in the region or not a Voronoi vertex";
        return false;
    }
    ++stats.vertex_tests;
    return segment_mode ? try_add_segment(v) : try_add_point(v);
}

// point insertion: each face around v keeps one run of region vertices, and
// only a vanishing face may be taken whole
bool Builder::face_runs_ok(int v, bool& full_ok) {
    auto joined_pin = [&](int u) {
        int k = pin_index(u);
        return k >= 0 && pins[k].joined;
    };
    int h0 = verts[v].edge, h = h0;
    do {
        int f = edges[h].face;
        int cnt = face_mark[f] == epoch ? face_runs[f] : 0;
        int u1 = dest(h);
        bool c1 = dest_in_region(h) || (joined_pin(u1) && edge_in_conflict(h));
        int g = edges[h].prev;
        int u2 = edges[g].origin;
        bool c2 = dest_in_region(g ^ 1) || (joined_pin(u2) && edge_in_conflict(g));
        if (cnt > 0 && !c1 && !c2) return reject(v, "a second run in one face");
        if (c1 && c2) {
            if (vanish_ok(f)) full_ok = true;
            else return reject(v, "it would take a whole face");
        }
        h = ccw_out(h);
    } while (h != h0);
    return true;
}

// pins v connects to join the region: their conflict occurrences must then
// continue the runs of their faces
bool Builder::pin_runs_ok(int v, const int (&pin)[2], bool& full_ok) {
    const int h0 = verts[v].edge;
    auto on_v = [&](int f) {
        int hh = h0;
        do {
            if (edges[hh].face == f) return true;
            hh = ccw_out(hh);
        } while (hh != h0);
        return false;
    };
    for (int k = 0; k < 2; ++k) {
        if (pin[k] == 0) continue;
        int p = pins[k].vertex, g0 = verts[p].edge, g = g0;
        do {
            int g2 = ccw_out(g);
            bool a = edge_in_conflict(g), b = edge_in_conflict(g2);
            if (a || b) {
                int f = edges[g].face;
                int cnt = (face_mark[f] == epoch ? face_runs[f] : 0) + (on_v(f) ? 1 : 0);
                bool ca = a && (in_region(dest(g)) || dest(g) == v);
                bool cb = b && (in_region(dest(g2)) || dest(g2) == v);
                if (cnt > 0 && !ca && !cb) return reject(v, "a pin's run apart in one face");
                if (ca && cb) {
                    if (vanish_ok(f)) full_ok = true;
                    else return reject(v, "a pin would take a whole face");
                }
            }
            g = g2;
        } while (g != g0);
    }
    return true;
}

bool Builder::try_add_point(int v) {
    int tree = 0, pin[2] = {0, 0};
    count_links(v, tree, pin);
    bool cycle = tree >= 2 || pin[0] >= 2 || pin[1] >= 2;
    bool full_ok = false;
    if (!face_runs_ok(v, full_ok) || !pin_runs_ok(v, pin, full_ok)) return false;
    if (cycle && !full_ok) return reject(v, "it would close a cycle");
    join_region(v);
    int h0 = verts[v].edge, h = h0;
    do {
        touch_face(edges[h].face);
        ++face_runs[edges[h].face];
        h = ccw_out(h);
    } while (h != h0);
    for (int k = 0; k < 2; ++k) {
        if (pin[k] == 0) continue;
        pins[k].joined = true;
        int p = pins[k].vertex, g0 = verts[p].edge, g = g0;
        do {
            int g2 = ccw_out(g);
            if (edge_in_conflict(g) || edge_in_conflict(g2)) {
                touch_face(edges[g].face);
                ++face_runs[edges[g].face];
            }
            g = g2;
        } while (g != g0);
    }
    return true;
}

// segment insertion: edges from v to the region that are not in conflict all
// along get a split vertex (a segment's conflict along an edge can have a gap)
void Builder::split_partial_edges(int v, const Site& s) {
    int h0 = verts[v].edge, h = h0, guard = 0;
    do {
        if (dest_in_region(h) && !vanishing(edges[h].face) && !vanishing(edges[h ^ 1].face)) {
            int u = dest(h);
            double us = edge_gap(h, s);
            if (!std::isnan(us)) {
                if (tracing()) note("    split edge %d to %d at u %g\n", h, u, us);
                splits.push_back(split_edge(h, us, VK_SPLIT));
            }
        }
        h = ccw_out(h);
        if (++guard > 100000) internal("vertex rotation does not close");
    } while (h != h0);
}

bool Builder::try_add_segment(int v) {
    const Site& s = sites[current_site];
    if (tracing()) note("  try %d at %g %g margin %g\n", v, verts[v].p.x, verts[v].p.y, margin(v, s));
    split_partial_edges(v, s);
    int tree = 0, pin[2] = {0, 0};
    count_links(v, tree, pin);
    if (!region.empty() && tree == 0) return reject(v, "not connected to the region");
    bool cycle = tree >= 2 || pin[0] >= 2 || pin[1] >= 2;
    if (cycle) {
        // only a vanishing end point face may be closed off
        bool ok = false;
        int h0 = verts[v].edge, h = h0;
        do {
            int f = edges[h].face;
            if (vanish_ok(f) && face_all_in(f, v)) ok = true;
            h = ccw_out(h);
        } while (h != h0);
        if (!ok) {
            if (tracing()) trace_faces_around(v);
            return reject(v, "it would close a cycle");
        }
    }
    join_region(v);
    for (int k = 0; k < 2; ++k)
        if (pin[k] > 0) pins[k].joined = true;
    return true;
}

// takes the queued vertices nearest conflict first; push_neighbours queues
// the neighbours of a vertex that joined
template <class Push>
void Builder::drain(Push& push_neighbours) {
    while (!queue.empty()) {
        auto [m, v] = queue_pop();
        if (in_region(v)) continue;
        if (!queue.empty()) prefetch_neighbours(queue.front().second);
        if (try_add(v)) push_neighbours(v);
        else if (opt.validate && m < -1e-7) rejected.push_back({v, reject_reason});
    }
    if (opt.validate) note_rejected();
}

// grows the conflict region of site si from the candidate seeds
void Builder::grow(int si) {
    const Site& s = sites[si];
    std::sort(seeds.begin(), seeds.end());
    region.clear();
    queue.clear();
    bool started = false;
    for (auto& sd : seeds) {
        if (try_add(sd.second)) {
            started = true;
            break;
        }
    }
    if (!started) {
        if (opt.log) trace_seeds();
        internal("no seed vertex for site " + std::to_string(si));
    }
    auto push_neighbours = [&](int v) {
        int h0 = verts[v].edge, h = h0;
        do {
            int u = dest(h);
            if (!in_region(u) && verts[u].kind == VK_REGULAR) {
                double hu = margin(u, s);
                if (hu < 0) {
                    queue_push(hu, u);
                    prefetch_edges_at(h);
                }
            }
            h = ccw_out(h);
        } while (h != h0);
    };
    push_neighbours(region[0]);
    drain(push_neighbours);
}

// grows from region[first..]; relax > 0 also takes vertices whose conflict is
// within relax * (clearance + scale) of undecided, with the segment's slab
// widened by as much (and edge gaps that small ignored)
void Builder::grow_from(std::size_t first, double relax) {
    const Site& s = sites[current_site];
    relax_now = relax;
    queue.clear();
    auto push_neighbours = [&](int v) {
        int h0 = verts[v].edge, h = h0;
        do {
            int u = dest(h);
            if (!in_region(u) && verts[u].kind == VK_REGULAR) {
                double tol = relax * (verts[u].clearance + scale);
                double hu = relax > 0 ? margin_relaxed(u, s, tol) : margin(u, s);
                if (hu < tol) queue_push(hu, u);
            }
            h = ccw_out(h);
        } while (h != h0);
    };
    std::size_t n = region.size();
    for (std::size_t i = first; i < n; ++i) push_neighbours(region[i]);
    drain(push_neighbours);
    relax_now = 0;
}

}  // namespace intaglio::voronoi::build
