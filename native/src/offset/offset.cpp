#include "offset/offset.hpp"

#include <algorithm>
#include <array>
#include <tuple>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <string>
#include <utility>

#include "common/errors.hpp"

namespace intaglio::offset {

namespace {

using std::numbers::pi;

Vec2 vertex_xy(const voronoi::Diagram& d, std::int64_t v) { return {d.vxy[2 * v], d.vxy[2 * v + 1]}; }

double vertex_clearance(const voronoi::Diagram& d, std::int64_t v) {
    return v < 0 ? std::numeric_limits<double>::infinity() : d.vclear[std::size_t(v)];
}

Vec2 unit(Vec2 v) {
    double l = norm(v);
    return l > 0 ? v / l : Vec2{0, 0};
}

// Angle step that keeps the chord of an arc of radius r within tol of it.
double arc_step(double r, double tol) {
    if (!(r > tol)) return pi / 2;
    return std::min(pi / 8, 2 * std::acos(1 - tol / r));
}

}  // namespace

Region::Region(const std::vector<Loop>& raw, Progress* progress) {
    prepared_ = prepare_outlines(raw);
    std::vector<double> segs;
    std::vector<std::int64_t> loop_start;
    std::int64_t nv = 0;
    for (const Loop& L : prepared_.loops) {
        loop_start.push_back(nv);
        const std::size_t n = L.size();
        for (std::size_t k = 0; k < n; ++k) {
            Vec2 a = L[k], b = L[(k + 1) % n];
            segs.insert(segs.end(), {a.x, a.y, b.x, b.y});
            seg_a_.push_back(a);
            seg_b_.push_back(b);
            seg_v0_.push_back(nv + std::int64_t(k));
            seg_v1_.push_back(nv + std::int64_t((k + 1) % n));
        }
        nv += std::int64_t(n);
    }
    // Reflex flags of the loop vertices (material on the left: a right turn is reflex).
    std::vector<char> reflex(static_cast<std::size_t>(nv), 0);
    std::vector<Vec2> vpos(static_cast<std::size_t>(nv)), vin(static_cast<std::size_t>(nv)),
        vout(static_cast<std::size_t>(nv));
    for (std::size_t l = 0; l < prepared_.loops.size(); ++l) {
        const Loop& L = prepared_.loops[l];
        const std::size_t n = L.size();
        for (std::size_t k = 0; k < n; ++k) {
            Vec2 p = L[(k + n - 1) % n], v = L[k], q = L[(k + 1) % n];
            reflex[std::size_t(loop_start[l]) + k] = cross(v - p, q - v) < 0;
            vpos[std::size_t(loop_start[l]) + k] = v;
            vin[std::size_t(loop_start[l]) + k] = unit(v - p);
            vout[std::size_t(loop_start[l]) + k] = unit(q - v);
        }
    }
    vd_ = voronoi::build_voronoi(nullptr, 0, segs.data(), seg_a_.size(), progress);

    faces_.resize(vd_.f_kind.size());
    for (std::size_t f = 0; f < faces_.size(); ++f) {
        SiteInfo& s = faces_[f];
        const std::int64_t idx = vd_.f_index[f];
        if (vd_.f_kind[f] == voronoi::SITE_SEGMENT) {
            s.segment = true;
            s.seg = int(idx);
            s.a = seg_a_[std::size_t(idx)];
            s.b = seg_b_[std::size_t(idx)];
            s.d_in = s.d_out = unit(s.b - s.a);
        } else if (vd_.f_kind[f] == voronoi::SITE_ENDPOINT) {
            s.vertex = vd_.f_end[f] ? seg_v1_[std::size_t(idx)] : seg_v0_[std::size_t(idx)];
            s.a = vpos[std::size_t(s.vertex)];
            s.reflex = reflex[std::size_t(s.vertex)];
            s.d_in = vin[std::size_t(s.vertex)];
            s.d_out = vout[std::size_t(s.vertex)];
        } else {
            throw InputError("offset: the diagram has an isolated point site (internal error)");
        }
    }
    {
        const std::size_t nvd = vd_.vclear.size();
        v_first_.assign(nvd + 1, 0);
        for (std::int64_t v : vd_.e_origin)
            if (v >= 0) ++v_first_[std::size_t(v) + 1];
        for (std::size_t v = 0; v < nvd; ++v) v_first_[v + 1] += v_first_[v];
        v_out_.assign(std::size_t(v_first_[nvd]), 0);
        std::vector<std::int64_t> fill(v_first_.begin(), v_first_.end() - 1);
        for (std::size_t e = 0; e < vd_.e_origin.size(); ++e)
            if (vd_.e_origin[e] >= 0) v_out_[std::size_t(fill[std::size_t(vd_.e_origin[e])]++)] = std::int64_t(e);
    }
    for (std::size_t e = 0; e < vd_.e_origin.size(); ++e) {
        std::int64_t v = vd_.e_origin[e];
        if (v < 0) continue;
        double c = vd_.vclear[std::size_t(v)];
        if (c > max_clearance_ && face_material(vd_.e_face[e], vertex_xy(vd_, v), true)) max_clearance_ = c;
    }
}

bool Region::face_material(std::int64_t face, Vec2 at, bool inside) const {
    const SiteInfo& s = faces_[std::size_t(face)];
    if (s.segment) return (cross(s.b - s.a, at - s.a) > 0) == inside;
    return s.reflex == inside;
}

Vec2 Region::crossing(std::int64_t e, double t) const {
    // Always from the even half-edge, so both twins give the same bits.
    const std::int64_t h = e & ~std::int64_t(1);
    const voronoi::Curve& c = vd_.curve(h);
    const double u0 = vd_.e_u[2 * h], u1 = vd_.e_u[2 * h + 1];
    double u = voronoi::curve_param_at_clearance(c, u0, u1, t);
    if (std::isnan(u)) {
        // Rounding at an end: take the end whose clearance is nearer t.
        double c0 = vertex_clearance(vd_, vd_.e_origin[h]), c1 = vertex_clearance(vd_, vd_.e_origin[h ^ 1]);
        u = std::fabs(c0 - t) <= std::fabs(c1 - t) ? u0 : u1;
        if (!std::isfinite(u)) u = std::isfinite(u0) ? u0 : u1;
    }
    return voronoi::curve_point(c, u);
}

std::vector<OffsetLoop> Region::offset(double t) const {
    std::vector<OffsetLoop> loops;
    if (!std::isfinite(t)) throw InputError("offset distance must be finite, got " + std::to_string(t));
    if (t == 0) {
        for (const Loop& L : prepared_.loops) {
            OffsetLoop o;
            for (std::size_t k = 0; k < L.size(); ++k) {
                o.pieces.push_back(Piece{0, L[k], L[(k + 1) % L.size()], {}, 0, false});
                o.cross_edges.push_back(-1);
            }
            loops.push_back(std::move(o));
        }
        return loops;
    }
    const bool inside = t > 0;
    const double d = std::fabs(t);
    const std::size_t ne = vd_.e_origin.size();
    auto above = [&](std::int64_t v) { return vertex_clearance(vd_, v) > d; };
    auto down = [&](std::int64_t e) { return above(vd_.e_origin[e]) && !above(vd_.e_origin[e ^ 1]); };
    auto up = [&](std::int64_t e) { return !above(vd_.e_origin[e]) && above(vd_.e_origin[e ^ 1]); };
    std::vector<char> used(ne, 0);
    for (std::size_t start = 0; start < ne; ++start) {
        if (used[start] || !down(std::int64_t(start))) continue;
        Vec2 q0 = crossing(std::int64_t(start), d);
        if (!face_material(vd_.e_face[start], q0, inside)) continue;
        OffsetLoop loop;
        std::int64_t cur = std::int64_t(start);
        Vec2 q = q0;
        std::size_t guard = 0;
        for (;;) {
            used[std::size_t(cur)] = 1;
            std::int64_t p = vd_.e_prev[std::size_t(cur)];
            std::size_t steps = 0;
            while (!up(p)) {
                p = vd_.e_prev[std::size_t(p)];
                if (++steps > ne) throw InputError("offset: a diagram face has no matching crossing (internal error)");
            }
            Vec2 pt = crossing(p, d);
            const SiteInfo& site = faces_[std::size_t(vd_.e_face[std::size_t(cur)])];
            Piece piece;
            piece.p0 = q;
            piece.p1 = pt;
            if (!site.segment) {
                // Clockwise arc about the end point from q to pt.
                double a0 = std::atan2(q.y - site.a.y, q.x - site.a.x);
                double a1 = std::atan2(pt.y - site.a.y, pt.x - site.a.x);
                double sweep = a0 - a1;
                while (sweep < 0) sweep += 2 * pi;
                while (sweep >= 2 * pi) sweep -= 2 * pi;
                if (sweep > 0 && sweep < 1.5 * pi) {
                    piece.kind = 1;
                    piece.c = site.a;
                    piece.r = d;
                    piece.ccw = false;
                }
            }
            loop.pieces.push_back(piece);
            loop.cross_edges.push_back(cur >> 1);
            cur = p ^ 1;
            q = pt;
            if (cur == std::int64_t(start)) break;
            if (used[std::size_t(cur)] || ++guard > ne)
                throw InputError("offset: the walk at distance " + std::to_string(t) +
                                 " did not close (internal error)");
        }
        if (!inside) {
            // Region on the left: reverse the walk.
            std::reverse(loop.pieces.begin(), loop.pieces.end());
            for (Piece& pc : loop.pieces) {
                std::swap(pc.p0, pc.p1);
                if (pc.kind == 1) pc.ccw = !pc.ccw;
            }
            // cross_edges[i] is the edge at the start of piece i.
            std::vector<std::int64_t> ce(loop.cross_edges.size());
            const std::size_t m = ce.size();
            for (std::size_t i = 0; i < m; ++i) ce[i] = loop.cross_edges[(2 * m - i) % m];
            loop.cross_edges.swap(ce);
        }
        // A loop that has shrunk to (almost) a point bounds nothing: drop it.
        double perimeter = 0;
        for (const Piece& pc : loop.pieces) perimeter += norm(pc.p1 - pc.p0);
        if (perimeter <= 1e-9 * std::max(1.0, d)) continue;
        loops.push_back(std::move(loop));
    }
    return loops;
}

std::vector<Vec2> Region::sample(const OffsetLoop& loop, double tolerance) {
    std::vector<Vec2> out;
    for (const Piece& p : loop.pieces) {
        if (!out.empty() && norm(out.back() - p.p0) <= 1e-12) {
        } else {
            out.push_back(p.p0);
        }
        if (p.kind == 1) {
            double a0 = std::atan2(p.p0.y - p.c.y, p.p0.x - p.c.x);
            double a1 = std::atan2(p.p1.y - p.c.y, p.p1.x - p.c.x);
            double sweep = p.ccw ? a1 - a0 : a0 - a1;
            while (sweep < 0) sweep += 2 * pi;
            int n = int(std::ceil(sweep / arc_step(p.r, tolerance)));
            for (int i = 1; i < n; ++i) {
                double a = a0 + (p.ccw ? 1 : -1) * sweep * double(i) / double(n);
                out.push_back(p.c + Vec2{std::cos(a), std::sin(a)} * p.r);
            }
        }
    }
    if (out.size() > 1 && norm(out.back() - out.front()) <= 1e-12) out.pop_back();
    return out;
}

double Region::far_side_max_from(std::int64_t start, double t) const {
    if (start < 0) return t;
    double best = vd_.vclear[std::size_t(start)];
    std::vector<std::int64_t> stack{start};
    std::vector<char> seen(vd_.vclear.size(), 0);
    seen[std::size_t(start)] = 1;
    while (!stack.empty()) {
        std::int64_t v = stack.back();
        stack.pop_back();
        for (std::int64_t j = v_first_[std::size_t(v)]; j < v_first_[std::size_t(v) + 1]; ++j) {
            std::int64_t w = vd_.e_origin[std::size_t(v_out_[std::size_t(j)] ^ 1)];
            if (w < 0 || seen[std::size_t(w)] || !(vd_.vclear[std::size_t(w)] > t)) continue;
            seen[std::size_t(w)] = 1;
            best = std::max(best, vd_.vclear[std::size_t(w)]);
            stack.push_back(w);
        }
    }
    return best;
}

std::vector<LevelLoop> Region::levels(const std::vector<double>& distances, double tolerance, int threads) const {
    // The nesting comes from the diagram: the part of the diagram inside one component of
    // the far region {clearance > d} is connected (and never crosses the outline), so
    // labelling the diagram vertices above d by a flood from each counter-clockwise loop
    // names the component of every vertex. A loop's own component (and, one level down,
    // its parent) is the label of the vertex above the first diagram edge it crosses.
    std::vector<std::vector<LevelLoop>> per(distances.size());
    std::vector<std::vector<std::int64_t>> seed(distances.size());
    parallel_for(distances.size(), 1, threads, nullptr, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
            const double d = distances[i];
            for (const OffsetLoop& o : offset(d)) {
                LevelLoop L;
                L.points = sample(o, tolerance);
                if (L.points.size() < 2) continue;
                L.level = int(i);
                L.ccw = signed_area(L.points) > 0;
                std::int64_t v = -1;
                if (!o.cross_edges.empty() && o.cross_edges[0] >= 0) {
                    std::int64_t a = vd_.e_origin[std::size_t(2 * o.cross_edges[0])];
                    std::int64_t c = vd_.e_origin[std::size_t(2 * o.cross_edges[0] + 1)];
                    v = (a >= 0 && vd_.vclear[std::size_t(a)] > d) ? a : c;
                    if (v >= 0 && !(vd_.vclear[std::size_t(v)] > d)) v = -1;
                }
                per[i].push_back(std::move(L));
                seed[i].push_back(v);
            }
        }
    });
    std::vector<LevelLoop> out;
    std::vector<std::int64_t> start;
    std::vector<std::size_t> first(distances.size() + 1, 0);
    for (std::size_t i = 0; i < per.size(); ++i) {
        first[i] = out.size();
        for (std::size_t j = 0; j < per[i].size(); ++j) {
            out.push_back(std::move(per[i][j]));
            start.push_back(seed[i][j]);
        }
    }
    first[per.size()] = out.size();

    const std::size_t nvd = vd_.vclear.size();
    std::vector<int> label_prev, label(nvd, -1);
    std::vector<double> comp_max(out.size(), 0);
    std::vector<char> fallback(out.size(), 0);
    for (std::size_t lv = 0; lv < distances.size(); ++lv) {
        const double d = distances[lv];
        label_prev.swap(label);
        label.assign(nvd, -1);
        for (std::size_t i = first[lv]; i < first[lv + 1]; ++i) {
            if (!out[i].ccw) continue;
            const std::int64_t v0 = start[i];
            if (v0 < 0 || label[std::size_t(v0)] >= 0) {
                fallback[i] = 1;
                continue;
            }
            double best = vd_.vclear[std::size_t(v0)];
            std::vector<std::int64_t> stack{v0};
            label[std::size_t(v0)] = int(i);
            while (!stack.empty()) {
                std::int64_t v = stack.back();
                stack.pop_back();
                for (std::int64_t j = v_first_[std::size_t(v)]; j < v_first_[std::size_t(v) + 1]; ++j) {
                    std::int64_t w = vd_.e_origin[std::size_t(v_out_[std::size_t(j)] ^ 1)];
                    if (w < 0 || label[std::size_t(w)] >= 0 || !(vd_.vclear[std::size_t(w)] > d)) continue;
                    label[std::size_t(w)] = int(i);
                    best = std::max(best, vd_.vclear[std::size_t(w)]);
                    stack.push_back(w);
                }
            }
            comp_max[i] = best;
        }
        for (std::size_t i = first[lv]; i < first[lv + 1]; ++i) {
            LevelLoop& L = out[i];
            const std::int64_t v0 = start[i];
            if (L.ccw) {
                L.component = int(i);
            } else {
                L.component = v0 >= 0 ? label[std::size_t(v0)] : -1;
                if (L.component < 0 || !out[std::size_t(L.component)].ccw) fallback[i] = 1;
            }
            L.parent = -1;
            if (lv > 0) {
                L.parent = v0 >= 0 ? label_prev[std::size_t(v0)] : -1;
                if (L.parent < 0) fallback[i] = 1;
            }
        }
    }
    // Containment tests of the sampled loops, only where the diagram gave no answer
    // (a loop whose crossings all sit on vertices exactly at its distance).
    std::vector<double> area(out.size());
    for (std::size_t i = 0; i < out.size(); ++i) area[i] = std::fabs(signed_area(out[i].points));
    auto container = [&](std::size_t lv, Vec2 p, std::size_t self) -> int {
        int best = -1;
        for (std::size_t j = first[lv]; j < first[lv + 1]; ++j) {
            if (j == self || !out[j].ccw) continue;
            if (point_in_loop(out[j].points, p) && (best < 0 || area[j] < area[std::size_t(best)])) best = int(j);
        }
        return best;
    };
    for (std::size_t i = 0; i < out.size(); ++i) {
        if (!fallback[i]) continue;
        LevelLoop& L = out[i];
        const std::size_t lv = std::size_t(L.level);
        L.component = L.ccw ? int(i) : container(lv, L.points[0], i);
        L.parent = lv > 0 ? container(lv - 1, L.points[0], out.size()) : -1;
        if (L.ccw && comp_max[i] == 0) comp_max[i] = far_side_max_from(start[i], distances[lv]);
    }
    for (std::size_t i = 0; i < out.size(); ++i) {
        const int c = out[i].component;
        out[i].local_max = c >= 0 ? comp_max[std::size_t(c)] : distances[std::size_t(out[i].level)];
        if (!(out[i].local_max >= distances[std::size_t(out[i].level)]))
            out[i].local_max = distances[std::size_t(out[i].level)];
    }
    return out;
}

bool Region::half_edge_on_axis(std::int64_t e, double cos_filter) const {
    const std::int64_t o = vd_.e_origin[std::size_t(e)], dst = vd_.e_origin[std::size_t(e ^ 1)];
    if (o < 0 || dst < 0) return false;
    const voronoi::Curve& c = vd_.curve(e);
    const double u0 = vd_.e_u[2 * e], u1 = vd_.e_u[2 * e + 1];
    Vec2 mid = voronoi::curve_point(c, 0.5 * (u0 + u1));
    const std::int64_t fa = vd_.e_face[std::size_t(e)], fb = vd_.e_face[std::size_t(e ^ 1)];
    if (!face_material(fa, mid, true) || !face_material(fb, mid, true)) return false;
    const SiteInfo& A = faces_[std::size_t(fa)];
    const SiteInfo& B = faces_[std::size_t(fb)];
    if (A.segment != B.segment) {
        const SiteInfo& S = A.segment ? A : B;
        const SiteInfo& P = A.segment ? B : A;
        if (P.vertex == seg_v0_[std::size_t(S.seg)] || P.vertex == seg_v1_[std::size_t(S.seg)]) return false;
    }
    // Sites whose outline runs the same way within the filter angle (every pair of their
    // directions, a site's own two included) only send a spike: see the header.
    const Vec2 da[2] = {A.d_in, A.d_out}, db[2] = {B.d_in, B.d_out};
    if (dot(A.d_in, A.d_out) <= cos_filter || dot(B.d_in, B.d_out) <= cos_filter) return true;
    for (const Vec2& x : da)
        for (const Vec2& y : db)
            if (dot(x, y) <= cos_filter) return true;
    return false;
}

VCarvePaths Region::vcarve(double half_angle, double max_depth, double tolerance, double filter_angle) const {
    if (!(half_angle > 0 && half_angle < pi / 2))
        throw InputError("vcarve: the V-bit angle must be between 0 and 180 degrees");
    if (!(tolerance > 0)) throw InputError("vcarve: tolerance must be positive");
    if (!(filter_angle >= 0 && filter_angle < pi / 2))
        throw InputError("vcarve: the filter angle must be between 0 and 90 degrees");
    const double tanh = std::tan(half_angle);
    const bool clamp = std::isfinite(max_depth) && max_depth > 0;
    const double r0 = clamp ? max_depth * tanh : std::numeric_limits<double>::infinity();
    VCarvePaths out = axis_chains(0.0, r0, -1.0 / tanh, tolerance, std::cos(filter_angle),
                                  clamp ? r0 : std::numeric_limits<double>::quiet_NaN());
    out.floor_clearance = r0;
    return out;
}

VCarvePaths Region::axis_chains(double lo, double hi, double z_scale, double tolerance, double cos_filter,
                                double contour_at) const {
    if (!(tolerance > 0)) throw InputError("axis: tolerance must be positive");
    const std::int64_t nv = std::int64_t(vd_.vclear.size());
    const std::size_t ne = vd_.e_origin.size();
    const std::int64_t lo_node = nv + std::int64_t(ne / 2);  // + k: edge k crosses `lo`
    const double zs = std::fabs(z_scale);

    struct GEdge {
        std::int64_t n0, n1;
        std::vector<Vec3> pts;
    };
    std::vector<GEdge> g;

    for (std::size_t k = 0; 2 * k < ne; ++k) {
        const std::int64_t e = std::int64_t(2 * k);
        if (!half_edge_on_axis(e, cos_filter)) continue;
        const std::int64_t o = vd_.e_origin[std::size_t(e)], dst = vd_.e_origin[std::size_t(e ^ 1)];
        const double c0 = vd_.vclear[std::size_t(o)], c1 = vd_.vclear[std::size_t(dst)];
        // -1: below lo, 0: in [lo, hi], 1: above hi
        auto band = [&](double c) { return c > hi ? 1 : (c < lo ? -1 : 0); };
        const int b0 = band(c0), b1 = band(c1);
        if (b0 == b1 && b0 != 0) continue;
        const voronoi::Curve& c = vd_.curve(e);
        const double u0 = vd_.e_u[2 * e], u1 = vd_.e_u[2 * e + 1];
        struct End {
            double u, cl;
            Vec2 p;
            std::int64_t node;
        };
        auto end_of = [&](int b, std::int64_t v, double cv, double uv) -> End {
            if (b == 0) return {uv, cv, vertex_xy(vd_, v), v};
            const double t = b > 0 ? hi : lo;
            double u = voronoi::curve_param_at_clearance(c, u0, u1, t);
            if (std::isnan(u)) u = uv;
            return {u, t, crossing(e, t), (b > 0 ? nv : lo_node) + std::int64_t(k)};
        };
        const End A = end_of(b0, o, c0, u0), B = end_of(b1, dst, c1, u1);
        double h;
        switch (c.kind) {
            case voronoi::CURVE_LINE:
                h = zs > 0 ? std::sqrt(8 * tolerance * c.a / zs) : std::numeric_limits<double>::infinity();
                break;
            case voronoi::CURVE_PARABOLA: h = std::sqrt(8 * tolerance * c.a / std::sqrt(1 + zs * zs)); break;
            default: h = std::numeric_limits<double>::infinity();
        }
        int n = 1;
        if (std::isfinite(h) && h > 0) n = int(std::min(1e5, std::ceil(std::fabs(B.u - A.u) / h)));
        n = std::max(n, 1);
        GEdge ge{A.node, B.node, {}};
        ge.pts.push_back({A.p.x, A.p.y, A.cl * z_scale});
        for (int i = 1; i < n; ++i) {
            double u = A.u + (B.u - A.u) * double(i) / double(n);
            Vec2 p = voronoi::curve_point(c, u);
            ge.pts.push_back({p.x, p.y, voronoi::curve_clearance(c, u) * z_scale});
        }
        ge.pts.push_back({B.p.x, B.p.y, B.cl * z_scale});
        g.push_back(std::move(ge));
    }
    VCarvePaths out;
    if (std::isfinite(contour_at) && contour_at < max_clearance_) {
        for (const OffsetLoop& L : offset(contour_at)) {
            const std::size_t m = L.pieces.size();
            for (std::size_t i = 0; i < m; ++i) {
                OffsetLoop one;
                one.pieces.push_back(L.pieces[i]);
                std::vector<Vec2> pts = sample(one, tolerance);
                GEdge ge{nv + L.cross_edges[i], nv + L.cross_edges[(i + 1) % m], {}};
                for (Vec2 p : pts) ge.pts.push_back({p.x, p.y, contour_at * z_scale});
                Vec2 end = L.pieces[i].p1;
                ge.pts.push_back({end.x, end.y, contour_at * z_scale});
                g.push_back(std::move(ge));
            }
        }
    }

    // Pair the edges at every node into straight-through continuations.
    const std::size_t nn = std::size_t(nv) + ne + 1;
    std::vector<std::vector<std::pair<std::size_t, int>>> at(nn);  // (edge, end)
    for (std::size_t i = 0; i < g.size(); ++i) {
        at[std::size_t(g[i].n0)].push_back({i, 0});
        at[std::size_t(g[i].n1)].push_back({i, 1});
    }
    // partner[2*edge + end] = (2*other + other_end) or -1
    std::vector<std::int64_t> partner(2 * g.size(), -1);
    auto leaving = [&](std::size_t edge, int end) {
        const auto& p = g[edge].pts;
        Vec3 a = end == 0 ? p.front() : p.back();
        for (std::size_t j = 1; j < p.size(); ++j) {
            Vec3 b = end == 0 ? p[j] : p[p.size() - 1 - j];
            Vec2 d{b.x - a.x, b.y - a.y};
            if (norm(d) > 1e-12) return unit(d);
        }
        return Vec2{0, 0};
    };
    for (auto& list : at) {
        if (list.size() < 2) continue;
        std::vector<Vec2> dir;
        for (auto [edge, end] : list) dir.push_back(leaving(edge, end));
        std::vector<std::tuple<double, std::size_t, std::size_t>> pairs;
        for (std::size_t i = 0; i < list.size(); ++i)
            for (std::size_t j = i + 1; j < list.size(); ++j) pairs.emplace_back(dot(dir[i], dir[j]), i, j);
        std::sort(pairs.begin(), pairs.end());
        std::vector<char> taken(list.size(), 0);
        for (auto [score, i, j] : pairs) {
            if (taken[i] || taken[j]) continue;
            if (list[i].first == list[j].first) continue;  // never pair an edge with itself
            taken[i] = taken[j] = 1;
            std::int64_t a = std::int64_t(2 * list[i].first) + list[i].second;
            std::int64_t b = std::int64_t(2 * list[j].first) + list[j].second;
            partner[std::size_t(a)] = b;
            partner[std::size_t(b)] = a;
        }
    }
    std::vector<char> done(g.size(), 0);
    auto trace = [&](std::size_t edge, int end, bool closed_loop) {
        std::vector<Vec3> chain;
        std::size_t cur = edge;
        int from = end;
        for (;;) {
            done[cur] = 1;
            const auto& p = g[cur].pts;
            if (from == 0) {
                for (std::size_t j = chain.empty() ? 0 : 1; j < p.size(); ++j) chain.push_back(p[j]);
            } else {
                for (std::size_t j = chain.empty() ? 0 : 1; j < p.size(); ++j) chain.push_back(p[p.size() - 1 - j]);
            }
            std::int64_t next = partner[2 * cur + std::size_t(1 - from)];
            if (next < 0) break;
            std::size_t ne2 = std::size_t(next >> 1);
            if (done[ne2]) break;
            cur = ne2;
            from = int(next & 1);
        }
        out.paths.push_back(std::move(chain));
        out.closed.push_back(closed_loop);
    };
    for (std::size_t i = 0; i < g.size(); ++i) {
        if (done[i]) continue;
        if (partner[2 * i] < 0) trace(i, 0, false);
        else if (partner[2 * i + 1] < 0) trace(i, 1, false);
    }
    for (std::size_t i = 0; i < g.size(); ++i)
        if (!done[i]) trace(i, 0, true);
    return out;
}

}  // namespace intaglio::offset
