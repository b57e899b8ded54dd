// Diagnostics of the construction (BuildOptions): structure validation after
// each insertion and the trace of one site's insertion. Read-only: nothing
// here changes the diagram or a decision of the build.
#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>

#include "voronoi/builder.hpp"

namespace intaglio::voronoi::build {

void Builder::note(const char* fmt, ...) const {
    if (!opt.log) return;
    char buf[512];
    va_list ap;
    va_start(ap, fmt);
    int n = std::vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    if (n > 0) opt.log->append(buf, std::min<std::size_t>(std::size_t(n), sizeof buf - 1));
}

namespace {
// distance to a closed site (a segment including its ends)
double closed_dist(const Site& s, Vec2 x) {
    if (s.kind != SK_SEGMENT) return length(x - s.a);
    Vec2 w = x - s.a;
    double t = std::clamp(dot(w, s.d), 0.0, s.len);
    return length(x - (s.a + s.d * t));
}
}  // namespace

// Topology and local geometry after an insertion: every face one boundary
// cycle holding all its half-edges, live vertex edges, next/prev/origin links,
// vertex clearances, and on which side of each edge each face lies.
void Builder::validate(const char* when, int si) const {
    {
        // every face is one boundary cycle holding all of its half-edges
        std::vector<int> cnt(faces.size(), 0);
        for (std::size_t h = 0; h < edges.size(); ++h)
            if (edges[h].face >= 0) ++cnt[edges[h].face];
        for (std::size_t f = 0; f < faces.size(); ++f) {
            if (faces[f].edge < 0) continue;
            int g0 = faces[f].edge, g = g0, n = 0;
            do {
                ++n;
                g = edges[g].next;
            } while (g != g0 && n <= cnt[f]);
            if (n != cnt[f])
                internal(std::string("validate after ") + when + " " + std::to_string(si) + ": face " +
                         std::to_string(f) + " (site " + std::to_string(faces[f].site) + ") is in pieces");
        }
    }
    for (std::size_t v = 0; v < verts.size(); ++v) {
        if (verts[v].kind == VK_DEAD || verts[v].kind == VK_INFINITY) continue;
        int h0 = verts[v].edge;
        if (h0 < 0 || edges[h0].origin != int(v) || edges[h0].face < 0)
            internal(std::string("validate after ") + when + " " + std::to_string(si) + ": vertex " +
                     std::to_string(v) + " (kind " + std::to_string(verts[v].kind) + ") has a stale edge");
    }
    for (std::size_t h = 0; h < edges.size(); ++h) {
        if (edges[h].face < 0) continue;
        auto bad = [&](const std::string& w) {
            internal(std::string("validate after ") + when + " " + std::to_string(si) + ": half-edge " +
                     std::to_string(h) + ": " + w);
        };
        if (edges[edges[h].next].prev != int(h)) bad("next/prev");
        if (edges[edges[h].next].face != edges[h].face) bad("next face");
        if (edges[edges[h].next].origin != dest(int(h))) bad("next origin");
        if (faces[edges[h].face].edge < 0) bad("dead face");
        int v = edges[h].origin;
        if (verts[v].kind == VK_DEAD) bad("dead origin");
        if (verts[v].kind == VK_REGULAR) {
            double dd = closed_dist(sites[faces[edges[h].face].site], verts[v].p);
            if (std::fabs(dd - verts[v].clearance) > 1e-6 * scale)
                bad("vertex " + std::to_string(v) + " clearance " + std::to_string(verts[v].clearance) + " but site " +
                    std::to_string(faces[edges[h].face].site) + " at " + std::to_string(dd));
        }
        // sidedness: just left of the edge's middle, the left face's site is
        // not farther than the right face's (open distances)
        double u0 = edges[h].u, u1 = edges[h ^ 1].u;
        if (std::isfinite(u0) && std::isfinite(u1) && std::fabs(u1 - u0) > 1e-7 * scale &&
            sites[faces[edges[h].face].site].kind != SK_FAR && sites[faces[edges[h ^ 1].face].site].kind != SK_FAR) {
            const Curve& c = edges.curve(h);
            double um = 0.5 * (u0 + u1), du = 1e-3 * (u1 - u0);
            Vec2 x = curve_point(c, um), tg = curve_point(c, um + du) - curve_point(c, um - du);
            double off = 1e-4 * std::min(std::fabs(u1 - u0), curve_clearance(c, um));
            Vec2 probe = x + perp(tg) * (off / norm(tg));
            if (curve_clearance(c, um) > 10 * scale) continue;  // near the emulated infinity
            double dl = site_distance(sites[faces[edges[h].face].site], probe), dr = site_distance(sites[faces[edges[h ^ 1].face].site], probe);
            if (dl > dr + 1e-9 * scale)
                bad("wrong side: left site " + std::to_string(faces[edges[h].face].site) + " at " + std::to_string(dl) +
                    ", right site " + std::to_string(faces[edges[h ^ 1].face].site) + " at " + std::to_string(dr));
        }
    }
}

// validate: vertices refused although clearly in conflict (the tolerances
// let the region miss them; harmless unless the structure check fails later)
void Builder::note_rejected() {
    const Site& s = sites[current_site];
    for (auto& [v, why] : rejected)
        if (!in_region(v) && verts[v].kind == VK_REGULAR)
            note("site %d: rejected vertex %d margin %g at %g %g (%s)\n", current_site, v,
                 site_distance(s, verts[v].p) - verts[v].clearance, verts[v].p.x, verts[v].p.y, why);
    rejected.clear();
}

// the seeds of an insertion that found no start, with their neighbourhoods
void Builder::trace_seeds() const {
    for (auto& [m, v] : seeds) {
        note("seed %d margin %g at %g %g clearance %g kind %d\n", v, m, verts[v].p.x, verts[v].p.y,
             verts[v].clearance, verts[v].kind);
        int h0 = verts[v].edge, h = h0;
        do {
            int u = dest(h), g = edges[h].prev, f = edges[h].face;
            note("   out %d -> %d (in %d pin %d conflict %d) face %d site %d runs %d | prev from %d conflict %d\n", h, u,
                 int(in_region(u)), pin_index(u), int(edge_in_conflict(h)), f, faces[f].site,
                 face_mark[f] == epoch ? face_runs[f] : 0, edges[g].origin, int(edge_in_conflict(g)));
            h = ccw_out(h);
        } while (h != h0);
    }
}

// the decision at an old end point of the segment being inserted
void Builder::trace_end_point(int k, Vec2 p, Vec2 end_s, bool le180, std::size_t n_conflict) const {
    int e = pins[k].site;
    note("segment %d end %d at %.17g %.17g other %.17g %.17g le180 %d segments %zu conflict edges %zu\n",
         current_site, k, p.x, p.y, end_s.x, end_s.y, int(le180), segments_at[e].size(), n_conflict);
    for (int q : segments_at[e]) note("   segment %d other end %.17g %.17g\n", q, other_end(q, e).x, other_end(q, e).y);
    int h0 = verts[pins[k].vertex].edge, h = h0;
    do {
        int w = dest(h);
        note("   out %d -> %d at %g %g faces %d/%d curve %d\n", h, w, verts[w].p.x, verts[w].p.y,
             faces[edges[h].face].site, faces[edges[h ^ 1].face].site, edges.curve(h).kind);
        h = ccw_out(h);
    } while (h != h0);
}

// the end point faces after the growth, and the region's reach to each pin
void Builder::trace_pins() const {
    const Site& s = sites[current_site];
    auto m = [&](int v) { return verts[v].kind == VK_REGULAR ? site_distance(s, verts[v].p) - verts[v].clearance : 0.0; };
    for (int k = 0; k < 2; ++k) {
        int f = sites[pins[k].site].face;
        note("pin %d site %d vertex %d face %d joined %d region %zu\n", k, pins[k].site, pins[k].vertex, f,
             int(pins[k].joined), region.size());
        if (f < 0) continue;
        int h0 = faces[f].edge, h = h0;
        do {
            int v = edges[h].origin;
            note("   vertex %d kind %d in %d margin %g at %.17g %.17g other site %d\n", v, verts[v].kind,
                 int(in_region(v)), m(v), verts[v].p.x, verts[v].p.y, faces[edges[h ^ 1].face].site);
            h = edges[h].next;
        } while (h != h0);
    }
}

// the faces around v with their region (*) and pin (p) vertices
void Builder::trace_faces_around(int v) const {
    int h0 = verts[v].edge, h = h0;
    do {
        int f = edges[h].face;
        const Site& fs = sites[faces[f].site];
        note("     face %d site %d kind %d at %.17g %.17g:", f, faces[f].site, fs.kind, fs.a.x, fs.a.y);
        int g0 = faces[f].edge, g = g0, n = 0;
        do {
            int w = edges[g].origin;
            note(" %d%s", w, in_region(w) ? "*" : (pin_index(w) >= 0 ? "p" : ""));
            g = edges[g].next;
        } while (g != g0 && ++n < 40);
        note("\n");
        h = ccw_out(h);
    } while (h != h0);
}

}  // namespace intaglio::voronoi::build
