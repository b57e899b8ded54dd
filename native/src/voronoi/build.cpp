// The build: distinct points (duplicates merged), the input checks, the
// insertion order (points in Hilbert order, then segments in a fixed
// pseudo-random order of rounds, each in Hilbert order), the output arrays,
// and build_voronoi's shift to a power-of-two grid near the drawing's centre.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "common/errors.hpp"
#include "voronoi/builder.hpp"

namespace intaglio::voronoi::build {

namespace {

struct PointRecord {
    Vec2 p;
    std::int64_t src;  // >= 0: input point; < 0: -(2*seg+end) - 1
};

struct Extent {
    double xmin = INF, xmax = -INF, ymin = INF, ymax = -INF;
    double size = 1;  // the larger side (or the magnitude for a drawing of one point)
};

// where the input's points and segment end points go: one site per distinct point
struct PointSites {
    std::vector<int> site_of;                  // per record: its site
    std::vector<int> sites;                    // the distinct point sites (numbers 3.., consecutive)
    std::vector<std::pair<Vec2, int>> lone;    // input points that are no segment's end
};

std::uint64_t hilbert(std::uint32_t x, std::uint32_t y, int order) {
    std::uint64_t d = 0;
    for (std::uint32_t s = 1u << (order - 1); s > 0; s >>= 1) {
        std::uint32_t rx = (x & s) > 0, ry = (y & s) > 0;
        d += std::uint64_t(s) * s * ((3 * rx) ^ ry);
        if (ry == 0) {
            if (rx == 1) {
                x = s - 1 - x;
                y = s - 1 - y;
            }
            std::swap(x, y);
        }
    }
    return d;
}

// the Hilbert index of p on a 2^16 grid over the drawing
std::uint64_t hilbert_key(Vec2 p, const Extent& box) {
    auto q = [](double f) { return std::uint32_t(std::clamp(f, 0.0, 1.0) * 65535.0); };
    return hilbert(q((p.x - box.xmin) / box.size), q((p.y - box.ymin) / box.size), 16);
}

// input points first, then segment end points
std::vector<PointRecord> point_records(const double* pts, std::size_t np, const double* segs, std::size_t ns) {
    std::vector<PointRecord> all;
    all.reserve(np + 2 * ns);
    for (std::size_t i = 0; i < np; ++i) all.push_back({Vec2(pts[2 * i], pts[2 * i + 1]), std::int64_t(i)});
    for (std::size_t i = 0; i < ns; ++i)
        for (int k = 0; k < 2; ++k)
            all.push_back({Vec2(segs[4 * i + 2 * k], segs[4 * i + 2 * k + 1]), -std::int64_t(2 * i + k) - 1});
    return all;
}

Extent extent_of(const std::vector<PointRecord>& all) {
    Extent box;
    for (auto& r : all) {
        box.xmin = std::min(box.xmin, r.p.x);
        box.xmax = std::max(box.xmax, r.p.x);
        box.ymin = std::min(box.ymin, r.p.y);
        box.ymax = std::max(box.ymax, r.p.y);
    }
    double ext = std::max({box.xmax - box.xmin, box.ymax - box.ymin, 1e-300});
    double mag = std::max({std::fabs(box.xmin), std::fabs(box.xmax), std::fabs(box.ymin), std::fabs(box.ymax)});
    if (ext < 1e-12 * mag) ext = std::max(mag, 1.0);
    box.size = ext;
    return box;
}

// One point site per distinct point, in x order; points closer than merge_tol
// to an earlier one merge into it (the face names the first input point, input
// points before segment end points).
PointSites merge_points(Builder& B, const std::vector<PointRecord>& all, double merge_tol) {
    std::vector<std::size_t> order(all.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        if (all[a].p.x != all[b].p.x) return all[a].p.x < all[b].p.x;
        if (all[a].p.y != all[b].p.y) return all[a].p.y < all[b].p.y;
        return a < b;
    });
    PointSites out;
    out.site_of.assign(all.size(), -1);
    std::vector<std::pair<Vec2, int>> recent;  // distinct points with x within merge_tol
    for (std::size_t i = 0; i < order.size(); ++i) {
        const PointRecord& r = all[order[i]];
        if (i > 0 && all[order[i - 1]].p == r.p) {
            out.site_of[order[i]] = out.site_of[order[i - 1]];
            continue;
        }
        while (!recent.empty() && recent.front().first.x < r.p.x - merge_tol) recent.erase(recent.begin());
        int near = -1;
        for (auto& [q, id] : recent)
            if (std::fabs(q.y - r.p.y) <= merge_tol && std::fabs(q.x - r.p.x) <= merge_tol) near = id;
        if (near >= 0) {
            out.site_of[order[i]] = near;
            continue;
        }
        Site s;
        s.kind = SK_POINT;
        s.a = r.p;
        if (r.src >= 0) {
            s.out_kind = SITE_POINT;
            s.out_index = int(r.src);
        } else {
            std::int64_t k = -r.src - 1;
            s.out_kind = SITE_ENDPOINT;
            s.out_index = int(k / 2);
            s.out_end = std::int8_t(k % 2);
        }
        B.sites.push_back(s);
        int id = int(B.sites.size()) - 1;
        out.site_of[order[i]] = id;
        out.sites.push_back(id);
        recent.push_back({r.p, id});
        if (recent.size() > 64) recent.erase(recent.begin());
        if (r.src >= 0) out.lone.push_back({r.p, int(r.src)});
    }
    return out;
}

// input points that are also segment end points are not lone
void drop_segment_ends(PointSites& ps, std::size_t np, std::size_t ns, std::size_t n_sites) {
    std::vector<char> is_end(n_sites, 0);
    for (std::size_t i = 0; i < ns; ++i) {
        is_end[ps.site_of[np + 2 * i]] = 1;
        is_end[ps.site_of[np + 2 * i + 1]] = 1;
    }
    std::vector<std::pair<Vec2, int>> keep;
    for (auto& [p, id] : ps.lone)
        if (!is_end[ps.site_of[id]]) keep.push_back({p, id});
    ps.lone.swap(keep);
}

void check_segment_input(const double* segs, std::size_t ns, const PointSites& ps, double merge_tol) {
    std::vector<SegRec> recs(ns);
    for (std::size_t i = 0; i < ns; ++i) {
        Vec2 a(segs[4 * i], segs[4 * i + 1]), b(segs[4 * i + 2], segs[4 * i + 3]);
        recs[i] = lex_less(a, b) ? SegRec{a, b, int(i)} : SegRec{b, a, int(i)};
    }
    if (ns > 0) check_segments(recs, ps.lone, merge_tol);
}

// the segment sites, in input order; returns their site numbers
std::vector<int> add_segment_sites(Builder& B, std::size_t np, std::size_t ns, const PointSites& ps) {
    std::vector<int> seg_sites(ns);
    for (std::size_t i = 0; i < ns; ++i) {
        Site s;
        s.kind = SK_SEGMENT;
        s.pa = ps.site_of[np + 2 * i];
        s.pb = ps.site_of[np + 2 * i + 1];
        if (s.pa == s.pb)
            throw InputError("segment " + std::to_string(i) +
                             " has zero length (its ends are closer than 1e-12 of the extent)");
        s.a = B.sites[s.pa].a;
        s.b = B.sites[s.pb].a;
        Vec2 ab = s.b - s.a;
        s.len = norm(ab);
        s.d = ab / s.len;
        s.n = perp(s.d);
        s.out_kind = SITE_SEGMENT;
        s.out_index = int(i);
        B.sites.push_back(s);
        seg_sites[i] = int(B.sites.size()) - 1;
    }
    return seg_sites;
}

// BRIO rounds: n fixed pseudo-random round numbers, round r with probability
// 2^-(r+1) (geometric in the random bits); later rounds are inserted first,
// each about half the size of the next.
std::vector<int> brio_rounds(std::size_t n, std::uint64_t seed) {
    std::uint64_t st = seed;
    std::vector<int> round(n);
    for (std::size_t i = 0; i < n; ++i) {
        st ^= st << 13;
        st ^= st >> 7;
        st ^= st << 17;
        int r = 0;
        std::uint64_t bits = st;
        while ((bits & 1) && r < 40) {
            ++r;
            bits >>= 1;
        }
        round[i] = r;
    }
    return round;
}

// Segments in a fixed pseudo-random order (the expected work of a randomized
// incremental construction; the input order would be adversarial for
// polygons). BRIO: random rounds (each twice the previous), each round in
// Hilbert order of the segment midpoints for memory locality.
std::vector<int> segment_order(const double* segs, std::size_t ns, const Extent& box) {
    std::vector<int> sorder(ns);
    std::iota(sorder.begin(), sorder.end(), 0);
    std::vector<int> round = brio_rounds(ns, 0x9E3779B97F4A7C15ull);
    std::vector<std::uint64_t> key(ns);
    for (std::size_t i = 0; i < ns; ++i) {
        double mx = 0.5 * (segs[4 * i] + segs[4 * i + 2]), my = 0.5 * (segs[4 * i + 1] + segs[4 * i + 3]);
        key[i] = hilbert_key(Vec2(mx, my), box);
    }
    std::sort(sorder.begin(), sorder.end(), [&](int a, int b) {
        if (round[a] != round[b]) return round[a] > round[b];
        if (key[a] != key[b]) return key[a] < key[b];
        return a < b;
    });
    return sorder;
}

// Point sites in Hilbert order: a walk from the point inserted last is short
// and the arrays grow in spatial order (a BRIO order, rounds each in Hilbert
// order, removes about 30% fewer vertices on random points but walks 2.5x as
// far and is slower here). The point sites are numbered in that order too, so
// the sites a walk or a new face reads are near each other in memory.
void hilbert_renumber(Builder& B, PointSites& ps, const Extent& box) {
    std::vector<std::pair<std::uint64_t, int>> hk;
    hk.reserve(ps.sites.size());
    for (int id : ps.sites) hk.push_back({hilbert_key(B.sites[id].a, box), id});
    std::sort(hk.begin(), hk.end());
    std::vector<int> renum(B.sites.size(), -1);
    std::vector<Site> moved;
    moved.reserve(hk.size());
    for (std::size_t i = 0; i < hk.size(); ++i) {
        renum[hk[i].second] = ps.sites[i];  // the point sites' numbers, reused in the new order
        moved.push_back(std::move(B.sites[hk[i].second]));
    }
    for (std::size_t i = 0; i < hk.size(); ++i) B.sites[ps.sites[i]] = std::move(moved[i]);
    for (int& id : ps.site_of) id = renum[id];
}

void insert_points(Builder& B, const std::vector<int>& point_sites, Progress* progress) {
    B.last_point = 0;
    std::size_t cnt = 0;
    for (int id : point_sites) {
        B.insert_point(id);
        if (B.opt.validate) B.validate("point", id);
        if (progress && (++cnt & 1023) == 0) {
            progress->advance(1024);
            progress->throw_if_cancelled();
        }
    }
}

void insert_segments(Builder& B, const std::vector<int>& seg_sites, const std::vector<int>& order, Progress* progress) {
    for (std::size_t i = 0; i < order.size(); ++i) {
        B.insert_segment(seg_sites[order[i]]);
        if (B.opt.validate) B.validate("segment", seg_sites[order[i]]);
        if (progress && (i & 1023) == 1023) {
            progress->advance(1024);
            progress->throw_if_cancelled();
        }
    }
}

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point& t) {
    auto now = Clock::now();
    double s = std::chrono::duration<double>(now - t).count();
    t = now;
    return s;
}

Diagram build_local(const double* pts, std::size_t np, const double* segs, std::size_t ns, Progress* progress,
                    const BuildOptions& opt, double coord_eps) {
    auto t = Clock::now();
    check_finite(pts, np, segs, ns);
    std::vector<PointRecord> all = point_records(pts, np, segs, ns);
    if (all.empty()) return Diagram{};
    const Extent box = extent_of(all);
    Builder B(opt, box.size, coord_eps);
    B.sites.reserve(3 + all.size() + ns);  // the far sites, at most one per point record, the segments
    B.init(Vec2((box.xmin + box.xmax) / 2, (box.ymin + box.ymax) / 2), 1e4 * box.size);
    // points closer than 1e-12 of the extent to an earlier one merge into it
    const double merge_tol = 1e-12 * box.size;
    PointSites ps = merge_points(B, all, merge_tol);
    hilbert_renumber(B, ps, box);
    B.reserve(ps.sites.size(), ns);
    drop_segment_ends(ps, np, ns, B.sites.size());
    check_segment_input(segs, ns, ps, merge_tol);
    if (progress) progress->set_total(ps.sites.size() + ns);
    B.stats.seconds_prepare = seconds_since(t);
    insert_points(B, ps.sites, progress);
    B.stats.seconds_points = seconds_since(t);
    std::vector<int> seg_sites = add_segment_sites(B, np, ns, ps);
    if (ns > 0) B.segments_at.resize(B.sites.size());
    insert_segments(B, seg_sites, segment_order(segs, ns, box), progress);
    if (opt.validate) B.validate("all segments", -1);
    B.split_apexes();
    if (opt.validate) B.validate("apexes", -1);
    B.stats.seconds_segments = seconds_since(t);
    Diagram out = B.output();
    B.stats.seconds_output = seconds_since(t);
    if (opt.stats) {
        *opt.stats = B.stats;
        opt.stats->vertex_slots = B.verts.size();
        opt.stats->half_edge_slots = B.edges.size();
    }
    return out;
}

}  // namespace

// the output arrays: the real faces (not the far sites'), their edges and
// vertices. (The maps from the builder's slots are int like the slots; the
// arrays filled in order are appended, so each is written once.)
Diagram Builder::output() const {
    Diagram d;
    std::vector<char> far(verts.size(), 0);
    // per face: does it stay (a real site's face that has not vanished)? Looked up
    // per half-edge, so kept in one small array rather than read from the sites
    std::vector<char> real(faces.size(), 0);
    for (std::size_t f = 0; f < faces.size(); ++f)
        real[f] = faces[f].edge >= 0 && sites[faces[f].site].kind != SK_FAR;
    auto real_face = [&](int f) { return f >= 0 && real[f]; };
    const std::size_t npairs = edges.size() / 2;
    for (std::size_t h = 0; h < edges.size(); ++h) {
        if (edges[h].face < 0) continue;
        if (!real_face(edges[h].face)) {
            far[edges[h].origin] = 1;
            far[edges[h ^ 1].origin] = 1;
        }
    }
    far[vertex_at_infinity] = 1;
    std::vector<int> vmap(verts.size(), -1);
    d.vxy.reserve(2 * verts.size());
    d.vclear.reserve(verts.size());
    d.vkind.reserve(verts.size());
    for (std::size_t v = 0; v < verts.size(); ++v) {
        if (verts[v].kind == VK_DEAD || verts[v].kind == VK_INFINITY || far[v]) continue;
        vmap[v] = int(d.vclear.size());
        d.vxy.push_back(verts[v].p.x);
        d.vxy.push_back(verts[v].p.y);
        d.vclear.push_back(verts[v].clearance);
        d.vkind.push_back(verts[v].kind == VK_END ? VERTEX_ENDPOINT
                                                  : (verts[v].kind == VK_APEX ? VERTEX_APEX : VERTEX_REGULAR));
    }
    std::vector<int> fmap(faces.size(), -1);
    d.f_kind.reserve(faces.size());
    d.f_index.reserve(faces.size());
    d.f_end.reserve(faces.size());
    for (std::size_t f = 0; f < faces.size(); ++f) {
        if (!real_face(int(f))) continue;
        fmap[f] = int(d.f_kind.size());
        const Site& s = sites[faces[f].site];
        d.f_kind.push_back(s.out_kind);
        d.f_index.push_back(s.out_index);
        d.f_end.push_back(s.out_end);
    }
    d.f_edge.assign(d.f_kind.size(), -1);
    // per twin pair: its number in the output (half-edge h is 2 * pmap[h / 2] + h % 2)
    std::vector<int> pmap(npairs, -1);
    int kept = 0;
    for (std::size_t k = 0; k < npairs; ++k) {
        std::size_t h = 2 * k;
        if (edges[h].face < 0) continue;
        if (!real_face(edges[h].face) || !real_face(edges[h + 1].face)) continue;
        pmap[k] = kept++;
    }
    auto out_edge = [&](int h) -> std::int64_t {
        int k = pmap[std::size_t(h) >> 1];
        return k < 0 ? -1 : 2 * std::int64_t(k) + (h & 1);
    };
    const std::size_t ne = 2 * std::size_t(kept);
    d.e_origin.reserve(ne);
    d.e_face.reserve(ne);
    d.e_curve.reserve(ne / 2);
    d.e_u.reserve(2 * ne);
    d.e_next.resize(ne);
    d.e_prev.resize(ne);
    for (std::size_t h = 0; h < edges.size(); ++h) {
        std::int64_t o = out_edge(int(h));
        if (o < 0) continue;
        int org = edges[h].origin, dst = edges[h ^ 1].origin;
        d.e_origin.push_back(vmap[org]);
        double u0 = edges[h].u, u1 = edges[h ^ 1].u;
        if (vmap[org] < 0) u0 = (u0 < u1) ? -INF : INF;
        if (vmap[dst] < 0) u1 = (u1 < u0) ? -INF : INF;
        d.e_u.push_back(u0);
        d.e_u.push_back(u1);
        if ((h & 1) == 0) d.e_curve.push_back(edges.curve(h));
        const int fo = fmap[edges[h].face];
        d.e_face.push_back(fo);
        // around infinity: skip the face's edges shared with the far sites
        int nx = edges[h].next, guard = 0;
        while (pmap[std::size_t(nx) >> 1] < 0) {
            nx = edges[nx].next;
            if (++guard > 100000000) internal("face chain does not close");
        }
        const std::int64_t on = out_edge(nx);
        d.e_next[o] = on;
        d.e_prev[on] = o;
        if (d.f_edge[fo] < 0) d.f_edge[fo] = o;
    }
    return d;
}

}  // namespace intaglio::voronoi::build

namespace intaglio::voronoi {

// Builds in coordinates relative to a shift c near the drawing's centre, on a
// power-of-two grid as coarse as the drawing's extent: every difference x - c is
// then exact (so the exact predicates see the same geometry), and a drawing far
// from the origin keeps the conditioning of one at the origin.
Diagram build_voronoi(const double* pts, std::size_t np, const double* segs, std::size_t ns, Progress* progress,
                      const BuildOptions& options) {
    double lo[2] = {build::INF, build::INF}, hi[2] = {-build::INF, -build::INF};
    bool finite = true;
    auto take = [&](const double* xy) {
        for (int k = 0; k < 2; ++k) {
            if (!std::isfinite(xy[k])) finite = false;
            lo[k] = std::min(lo[k], xy[k]);
            hi[k] = std::max(hi[k], xy[k]);
        }
    };
    for (std::size_t i = 0; i < np; ++i) take(pts + 2 * i);
    for (std::size_t i = 0; i < 2 * ns; ++i) take(segs + 2 * i);
    if (!finite || np + ns == 0) return build::build_local(pts, np, segs, ns, progress, options, 0);  // names the bad element
    double ext = std::max(hi[0] - lo[0], hi[1] - lo[1]);
    double mag = std::max({std::fabs(lo[0]), std::fabs(lo[1]), std::fabs(hi[0]), std::fabs(hi[1])});
    // the input's own position uncertainty, for the collinearity tolerance at end points
    const double coord_eps = 16 * std::numeric_limits<double>::epsilon() * mag;
    double shift[2] = {0, 0};
    if (ext > 0) {
        double cell = std::ldexp(1.0, std::ilogb(ext));
        for (int k = 0; k < 2; ++k) shift[k] = std::round(0.5 * (lo[k] + hi[k]) / cell) * cell;
    }
    if (shift[0] == 0 && shift[1] == 0) return build::build_local(pts, np, segs, ns, progress, options, coord_eps);
    std::vector<double> P(2 * np), Sg(4 * ns);
    bool exact = true;
    auto sub = [&](double x, double c) {
        double r, e;
        detail::two_sum(x, -c, r, e);
        if (e != 0) exact = false;
        return r;
    };
    for (std::size_t i = 0; i < 2 * np; ++i) P[i] = sub(pts[i], shift[i & 1]);
    for (std::size_t i = 0; i < 4 * ns; ++i) Sg[i] = sub(segs[i], shift[i & 1]);
    // (coordinates far finer than the drawing's precision: keep them as given)
    if (!exact) return build::build_local(pts, np, segs, ns, progress, options, coord_eps);
    Diagram d = build::build_local(P.data(), np, Sg.data(), ns, progress, options, coord_eps);
    for (std::size_t i = 0; i < d.vxy.size(); ++i) d.vxy[i] += shift[i & 1];
    for (Curve& c : d.e_curve) c.o = c.o + Vec2(shift[0], shift[1]);
    return d;
}

}  // namespace intaglio::voronoi
