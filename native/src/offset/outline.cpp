#include "offset/outline.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <utility>

#include "common/errors.hpp"

namespace intaglio::offset {

namespace {

std::string fmt_point(Vec2 p) {
    std::ostringstream s;
    s.precision(6);
    s << "(" << p.x << ", " << p.y << ")";
    return s.str();
}

double point_segment_distance(Vec2 p, Vec2 a, Vec2 b) {
    Vec2 ab = b - a;
    double l2 = norm2(ab);
    double t = l2 > 0 ? std::clamp(dot(p - a, ab) / l2, 0.0, 1.0) : 0.0;
    return norm(p - (a + ab * t));
}

// Distance from b to the infinite line through a and c (|a-c| > 0).
double line_distance(Vec2 b, Vec2 a, Vec2 c) {
    Vec2 ac = c - a;
    return std::fabs(cross(ac, b - a)) / norm(ac);
}

// Steps 2 and 3 of the cleaning (see the header), in place.
void clean_loop(Loop& pts, double eps) {
    bool changed = true;
    while (changed && pts.size() >= 3) {
        changed = false;
        // Repeated points, the closing one too.
        Loop out;
        out.reserve(pts.size());
        for (Vec2 p : pts)
            if (out.empty() || norm(p - out.back()) > eps) out.push_back(p);
        while (out.size() > 1 && norm(out.back() - out.front()) <= eps) out.pop_back();
        if (out.size() != pts.size()) changed = true;
        pts.swap(out);
        if (pts.size() < 3) break;
        // Spikes and collinear vertices: one sweep that drops vertex i when it
        // is within eps of the line through its (current) neighbours.
        out.clear();
        const std::size_t n = pts.size();
        std::vector<char> drop(n, 0);
        for (std::size_t i = 0; i < n; ++i) {
            // Previous kept vertex and next vertex.
            std::size_t ip = (i + n - 1) % n;
            while (drop[ip] && ip != i) ip = (ip + n - 1) % n;
            std::size_t in = (i + 1) % n;
            if (ip == i || in == i) break;
            Vec2 a = pts[ip], b = pts[i], c = pts[in];
            bool remove = false;
            if (norm(c - a) <= eps) {
                remove = true;  // a -> b -> a: the tip of a spike
            } else if (line_distance(b, a, c) <= eps) {
                remove = true;  // collinear: either straight through or doubling back
            }
            if (remove) {
                drop[i] = 1;
                changed = true;
            }
        }
        for (std::size_t i = 0; i < n; ++i)
            if (!drop[i]) out.push_back(pts[i]);
        pts.swap(out);
    }
}

struct Seg {
    int loop;  // index into the prepared loops
    int index; // segment index within the loop (from vertex index to index+1)
    Vec2 a, b;
};

// Orientation sign of c against the line a->b with a tolerance on the
// (length-normalised) distance.
int orient(Vec2 a, Vec2 b, Vec2 c) {
    double v = cross(b - a, c - a);
    return (v > 0) - (v < 0);
}

// True (and the meeting point) when the two segments cross or come closer than eps.
bool segments_meet(const Seg& s, const Seg& t, double eps, Vec2& where, bool& proper, int& which) {
    int o1 = orient(s.a, s.b, t.a), o2 = orient(s.a, s.b, t.b);
    int o3 = orient(t.a, t.b, s.a), o4 = orient(t.a, t.b, s.b);
    if (o1 * o2 < 0 && o3 * o4 < 0) {
        Vec2 r = s.b - s.a, q = t.b - t.a;
        double u = cross(t.a - s.a, q) / cross(r, q);
        where = s.a + r * u;
        // A crossing that stays within eps of an end point is a touch, not a crossing.
        double dmin = std::min({point_segment_distance(t.a, s.a, s.b), point_segment_distance(t.b, s.a, s.b),
                                point_segment_distance(s.a, t.a, t.b), point_segment_distance(s.b, t.a, t.b)});
        if (dmin > eps) {
            proper = true;
            return true;
        }
    }
    proper = false;
    struct Cand {
        double d;
        Vec2 p;
    };
    Cand c[4] = {{point_segment_distance(t.a, s.a, s.b), t.a},
                 {point_segment_distance(t.b, s.a, s.b), t.b},
                 {point_segment_distance(s.a, t.a, t.b), s.a},
                 {point_segment_distance(s.b, t.a, t.b), s.b}};
    const Cand* best = std::min_element(c, c + 4, [](const Cand& x, const Cand& y) { return x.d < y.d; });
    if (best->d <= eps) {
        where = best->p;
        which = int(best - c);
        return true;
    }
    return false;
}

struct Meeting {
    bool proper = false;
    std::pair<int, int> key;  // (lower, higher) global segment index: the order errors are reported in
    int loop_a = 0, seg_a = 0, loop_b = 0, seg_b = 0;
    Vec2 where;
    // a touch: the vertex that comes too close, the nearest point on the other segment
    int vertex_loop = 0, vertex_index = 0;
    Vec2 foot, other_a, other_b;
};

// Every pair of non-adjacent segments that cross or come closer than eps, through a
// uniform grid of segment boxes.
std::vector<Meeting> find_meetings(const std::vector<Loop>& loops, double eps) {
    std::vector<Seg> segs;
    double lo_x = std::numeric_limits<double>::infinity(), lo_y = lo_x, hi_x = -lo_x, hi_y = -lo_x;
    double total_len = 0;
    for (std::size_t l = 0; l < loops.size(); ++l) {
        const Loop& L = loops[l];
        for (std::size_t k = 0; k < L.size(); ++k) {
            Seg s{int(l), int(k), L[k], L[(k + 1) % L.size()]};
            segs.push_back(s);
            lo_x = std::min({lo_x, s.a.x, s.b.x});
            lo_y = std::min({lo_y, s.a.y, s.b.y});
            hi_x = std::max({hi_x, s.a.x, s.b.x});
            hi_y = std::max({hi_y, s.a.y, s.b.y});
            total_len += norm(s.b - s.a);
        }
    }
    std::vector<Meeting> out;
    if (segs.empty()) return out;
    double extent = std::max(hi_x - lo_x, hi_y - lo_y);
    double cell = std::max({2.0 * total_len / double(segs.size()), extent / 4096.0, 4 * eps});
    const std::int64_t nx = std::int64_t((hi_x - lo_x) / cell) + 1;
    std::vector<std::pair<std::int64_t, int>> entries;  // (cell id, segment)
    entries.reserve(segs.size() * 2);
    for (std::size_t s = 0; s < segs.size(); ++s) {
        const Seg& g = segs[s];
        auto cx0 = std::max<std::int64_t>(std::int64_t((std::min(g.a.x, g.b.x) - eps - lo_x) / cell), 0);
        auto cx1 = std::int64_t((std::max(g.a.x, g.b.x) + eps - lo_x) / cell);
        auto cy0 = std::max<std::int64_t>(std::int64_t((std::min(g.a.y, g.b.y) - eps - lo_y) / cell), 0);
        auto cy1 = std::int64_t((std::max(g.a.y, g.b.y) + eps - lo_y) / cell);
        for (auto cy = cy0; cy <= cy1; ++cy)
            for (auto cx = cx0; cx <= cx1; ++cx) entries.emplace_back(cy * (nx + 1) + cx, int(s));
    }
    std::sort(entries.begin(), entries.end());
    std::vector<std::pair<int, int>> seen;
    for (std::size_t b = 0; b < entries.size();) {
        std::size_t e = b;
        while (e < entries.size() && entries[e].first == entries[b].first) ++e;
        for (std::size_t i = b; i < e; ++i)
            for (std::size_t j = i + 1; j < e; ++j) {
                int si = entries[i].second, sj = entries[j].second;
                const Seg& s = segs[std::size_t(si)];
                const Seg& t = segs[std::size_t(sj)];
                if (s.loop == t.loop) {
                    int n = int(loops[std::size_t(s.loop)].size());
                    int d = std::abs(s.index - t.index);
                    if (d == 1 || d == n - 1) continue;  // adjacent: share a vertex
                }
                Meeting m;
                if (!segments_meet(s, t, eps, m.where, m.proper, m.vertex_index)) continue;
                m.key = std::minmax(si, sj);
                m.loop_a = segs[std::size_t(m.key.first)].loop;
                m.seg_a = segs[std::size_t(m.key.first)].index;
                m.loop_b = segs[std::size_t(m.key.second)].loop;
                m.seg_b = segs[std::size_t(m.key.second)].index;
                if (!m.proper) {
                    // vertex_index: 0/1 = t.a/t.b near s, 2/3 = s.a/s.b near t
                    const Seg& owner = m.vertex_index < 2 ? t : s;
                    const Seg& other = m.vertex_index < 2 ? s : t;
                    int end = m.vertex_index % 2;
                    int n = int(loops[std::size_t(owner.loop)].size());
                    m.vertex_loop = owner.loop;
                    m.vertex_index = (owner.index + end) % n;
                    Vec2 p = end ? owner.b : owner.a;
                    Vec2 ab = other.b - other.a;
                    double l2 = norm2(ab);
                    double u = l2 > 0 ? std::clamp(dot(p - other.a, ab) / l2, 0.0, 1.0) : 0.0;
                    m.foot = other.a + ab * u;
                    m.other_a = other.a;
                    m.other_b = other.b;
                }
                out.push_back(m);
            }
        b = e;
    }
    // A pair sharing several cells is found more than once: keep one of each.
    std::sort(out.begin(), out.end(), [](const Meeting& x, const Meeting& y) { return x.key < y.key; });
    out.erase(std::unique(out.begin(), out.end(), [](const Meeting& x, const Meeting& y) { return x.key == y.key; }),
              out.end());
    return out;
}

}  // namespace

double signed_area(const Loop& loop) {
    double a = 0;
    const std::size_t n = loop.size();
    if (n < 3) return 0;
    Vec2 o = loop[0];
    for (std::size_t i = 1; i + 1 < n; ++i) a += cross(loop[i] - o, loop[i + 1] - o);
    return 0.5 * a;
}

bool point_in_loop(const Loop& loop, Vec2 p) {
    bool inside = false;
    const std::size_t n = loop.size();
    for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
        Vec2 a = loop[j], b = loop[i];
        if ((a.y > p.y) != (b.y > p.y)) {
            double x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if (p.x < x) inside = !inside;
        }
    }
    return inside;
}

PreparedOutlines prepare_outlines(const std::vector<Loop>& raw, double eps) {
    PreparedOutlines out;
    double scale = 0;
    for (std::size_t i = 0; i < raw.size(); ++i)
        for (std::size_t k = 0; k < raw[i].size(); ++k) {
            Vec2 p = raw[i][k];
            if (!std::isfinite(p.x) || !std::isfinite(p.y))
                throw InputError("loop " + std::to_string(i) + " point " + std::to_string(k) + " is not finite");
            scale = std::max({scale, std::fabs(p.x), std::fabs(p.y)});
        }
    if (!(eps > 0)) eps = 1e-9 * std::max(1.0, scale);
    out.eps = eps;

    for (std::size_t i = 0; i < raw.size(); ++i) {
        Loop pts = raw[i];
        clean_loop(pts, eps);
        if (pts.size() < 3)
            throw InputError("loop " + std::to_string(i) + " has fewer than 3 distinct points after removing repeated "
                             "and collinear points (it encloses nothing)");
        out.loops.push_back(std::move(pts));
        out.source.push_back(int(i));
    }

    // Crossings and touches. A touch (a vertex within eps of a non-adjacent segment, no
    // proper crossing) is cleaned by moving the vertex 1000 eps straight away from that
    // segment, then everything is checked again (a few rounds); a proper crossing, or a
    // touch that will not go away (overlapping edges), raises.
    const double nudge = 1000 * eps;
    for (int round = 0;; ++round) {
        std::vector<Meeting> found = find_meetings(out.loops, eps);
        if (found.empty()) break;
        const Meeting* first_cross = nullptr;
        for (const Meeting& m : found)
            if (m.proper && (!first_cross || m.key < first_cross->key)) first_cross = &m;
        const Meeting& worst = first_cross ? *first_cross
                                           : *std::min_element(found.begin(), found.end(),
                                                               [](const Meeting& x, const Meeting& y) { return x.key < y.key; });
        if (first_cross || round >= 8) {
            std::string ls = std::to_string(out.source[std::size_t(worst.loop_a)]);
            std::string lt = std::to_string(out.source[std::size_t(worst.loop_b)]);
            if (worst.loop_a == worst.loop_b)
                throw InputError("loop " + ls + " crosses or touches itself at " + fmt_point(worst.where) +
                                 " (segments " + std::to_string(worst.seg_a) + " and " + std::to_string(worst.seg_b) +
                                 " of the cleaned loop); outlines must be simple closed curves");
            throw InputError("loops " + ls + " and " + lt + " cross or touch at " + fmt_point(worst.where) +
                             "; outlines must not overlap (combine overlapping shapes into one outline first)");
        }
        std::vector<std::pair<int, int>> moved;
        for (const Meeting& m : found) {
            std::pair<int, int> v{m.vertex_loop, m.vertex_index};
            if (std::find(moved.begin(), moved.end(), v) != moved.end()) continue;
            moved.push_back(v);
            Loop& L = out.loops[std::size_t(v.first)];
            const std::size_t n = L.size(), k = std::size_t(v.second);
            Vec2 p = L[k];
            Vec2 away = p - m.foot;
            if (norm(away) < 1e-300) {
                // Exactly on the segment: go to the side where the vertex's own neighbours are.
                Vec2 dir = m.other_b - m.other_a;
                Vec2 nrm{-dir.y, dir.x};
                Vec2 mid = (L[(k + n - 1) % n] + L[(k + 1) % n]) * 0.5;
                away = dot(mid - m.foot, nrm) >= 0 ? nrm : -nrm;
            }
            L[k] = m.foot + away * (nudge / norm(away));
        }
    }

    for (std::size_t i = 0; i < out.loops.size(); ++i)
        if (std::fabs(signed_area(out.loops[i])) <= eps * eps)
            throw InputError("loop " + std::to_string(out.source[i]) + " encloses no area");

    // Even-odd nesting.
    const std::size_t n = out.loops.size();
    std::vector<std::array<double, 4>> box(n);
    for (std::size_t i = 0; i < n; ++i) {
        double bx0 = 1e300, by0 = 1e300, bx1 = -1e300, by1 = -1e300;
        for (Vec2 p : out.loops[i]) {
            bx0 = std::min(bx0, p.x); by0 = std::min(by0, p.y);
            bx1 = std::max(bx1, p.x); by1 = std::max(by1, p.y);
        }
        box[i] = {bx0, by0, bx1, by1};
    }
    out.depth.assign(n, 0);
    out.parent.assign(n, -1);
    std::vector<double> area(n);
    for (std::size_t i = 0; i < n; ++i) area[i] = std::fabs(signed_area(out.loops[i]));
    for (std::size_t i = 0; i < n; ++i) {
        Vec2 p = out.loops[i][0];
        int parent = -1;
        for (std::size_t j = 0; j < n; ++j) {
            if (j == i) continue;
            const auto& b = box[j];
            if (p.x < b[0] || p.x > b[2] || p.y < b[1] || p.y > b[3]) continue;
            if (point_in_loop(out.loops[j], p)) {
                ++out.depth[i];
                // The innermost container is the one with the smallest area.
                if (parent < 0 || area[j] < area[std::size_t(parent)]) parent = int(j);
            }
        }
        out.parent[i] = parent;
    }
    for (std::size_t i = 0; i < n; ++i) {
        bool want_ccw = out.depth[i] % 2 == 0;
        if ((signed_area(out.loops[i]) > 0) != want_ccw) std::reverse(out.loops[i].begin(), out.loops[i].end());
    }
    return out;
}

}  // namespace intaglio::offset
