// Topology-oriented incremental Voronoi diagram of points and segments.
// See voronoi.hpp for the model and the output; this file is the construction.
#include "voronoi/voronoi.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstdint>
#include <limits>
#include <numeric>
#include <queue>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

#include "common/errors.hpp"
#include "voronoi/predicates.hpp"

namespace intaglio::voronoi {

double curve_param_at_clearance(const Curve& c, double u0, double u1, double t) {
    const double lo = std::min(u0, u1), hi = std::max(u0, u1);
    const double tol = 1e-12 * std::max(std::fabs(t), 1e-300);
    auto inside = [&](double u) -> double {
        double span = 1e-12 * std::max({std::fabs(lo), std::fabs(hi), 1.0});
        if (std::isnan(u)) return NAN;
        if (u < lo - span || u > hi + span) return NAN;
        return std::clamp(u, lo, hi);
    };
    // the clearance is monotone on the edge: check the range first
    double t0 = std::isfinite(u0) ? curve_clearance(c, u0) : INFINITY;
    double t1 = std::isfinite(u1) ? curve_clearance(c, u1) : INFINITY;
    double tmin = std::min(t0, t1), tmax = std::max(t0, t1);
    if (t < tmin - tol || t > tmax + tol) return NAN;
    double mid = std::isfinite(lo) && std::isfinite(hi) ? 0.5 * (lo + hi) : (std::isfinite(lo) ? lo + 1 : hi - 1);
    double sgn = mid >= 0 ? 1.0 : -1.0;
    switch (c.kind) {
        case CURVE_LINE: {
            double s = t * t - c.a * c.a;
            return inside(sgn * std::sqrt(std::max(s, 0.0)));
        }
        case CURVE_PARABOLA: {
            double s = 2 * c.a * t - c.a * c.a;
            return inside(sgn * std::sqrt(std::max(s, 0.0)));
        }
        default: {
            if (c.c1 == 0) return std::isfinite(mid) ? mid : lo;  // constant clearance
            return inside((t - c.c0) / c.c1);
        }
    }
}

namespace {

constexpr double INF = std::numeric_limits<double>::infinity();
enum : std::int8_t { VK_REG = 0, VK_END = 1, VK_APEX = 2, VK_INF = 3, VK_DEAD = 4, VK_SPLIT = 5 };
enum : std::int8_t { SK_POINT = 0, SK_SEG = 1, SK_FAR = 2 };

struct Site {
    std::int8_t kind = SK_POINT;
    Vec2 a, b, d, n;
    double len = 0;
    int pa = -1, pb = -1;  // segment: end point sites
    int face = -1;
    int vtx = -1;          // point: its end point vertex once a segment uses it
    std::vector<int> inc;  // point: segments using it, counter-clockwise
    std::int8_t okind = SITE_POINT;
    std::int64_t oindex = -1, oend = -1;
};
struct Vert {
    Vec2 p;
    double clr = 0;
    int edge = -1;
    std::int8_t kind = VK_REG;
};
struct HE {
    int origin = -1, next = -1, prev = -1, face = -1;
    double u = 0;
};
struct Face {
    int site = -1, edge = -1;
};

// debugging switches, read once per build: INTAGLIO_VOR_STATS=<site>, INTAGLIO_VOR_VALIDATE=1
bool g_stats = false, g_validate = false;
int g_stats_site = -1;

[[noreturn]] void internal(const std::string& what) {
    throw std::runtime_error("voronoi: internal topology error: " + what);
}

Vec2 perp(Vec2 v) { return {-v.y, v.x}; }

// Turn of a -> b around p, with directions closer than kCollinearRad to opposite
// counted as collinear: the end point's face between two such segments is a
// sliver the conflict tests (tolerances near 1e-9) cannot resolve, so the
// decisions at shared end points treat it as the exact continuation (the face
// vanishes; the bisector is the perpendicular through p, off by at most half the
// angle). Used the same way at every insertion, so the structure at an end point
// stays consistent. t_coord_eps is the input's own position uncertainty (a few
// ulps of its largest coordinate, before the build's shift): a cross product
// within what moving the ends by that much can change is collinear too.
thread_local double t_coord_eps = 0;
constexpr double kCollinearRad = 1e-7;
int orient_tol(Vec2 p, Vec2 a, Vec2 b) {
    Vec2 u = a - p, v = b - p;
    double cr = u.x * v.y - u.y * v.x;
    double lu = std::sqrt(u.x * u.x + u.y * u.y), lv = std::sqrt(v.x * v.x + v.y * v.y);
    double lim = kCollinearRad * lu * lv + t_coord_eps * (lu + lv);
    if (std::fabs(cr) <= lim && u.x * v.x + u.y * v.y < 0) return 0;
    return orient2d(p, a, b);
}
inline double len2(Vec2 v) { return std::sqrt(v.x * v.x + v.y * v.y); }

class Builder {
public:
    std::vector<Site> S;
    std::vector<Vert> V;
    std::vector<HE> E;
    std::vector<Curve> C;  // per pair
    std::vector<Face> F;
    std::vector<int> free_v, free_e;
    std::vector<unsigned> v_in, v_hs, e_rm, e_inc, f_st;
    std::vector<double> v_h;
    std::vector<int> v_tmp, f_cnt, f_exit, f_entry;
    unsigned epoch = 0;
    int vinf = -1;
    double scale = 1;
    int last_site = 0;
    std::size_t stat_walk = 0, stat_in = 0, stat_try = 0, stat_iter = 0, stat_cut = 0;
    bool dbg = false;
    double t_grow = 0, t_rebuild = 0, t_pre = 0;
    double pq_h_top = 0;
    std::vector<int> rejected;

    // ---------------------------------------------------------------- basics
    int dest(int h) const { return E[h ^ 1].origin; }
    int ccw_out(int h) const { return E[h].prev ^ 1; }

    int new_vertex(Vec2 p, double clr, std::int8_t kind) {
        int v;
        if (!free_v.empty()) {
            v = free_v.back();
            free_v.pop_back();
        } else {
            v = int(V.size());
            V.emplace_back();
            v_in.push_back(0);
            v_hs.push_back(0);
            v_h.push_back(0);
            v_tmp.push_back(-1);
        }
        V[v] = Vert{p, clr, -1, kind};
        v_in[v] = 0;
        v_hs[v] = 0;
        return v;
    }
    int new_pair() {
        int h;
        if (!free_e.empty()) {
            h = free_e.back();
            free_e.pop_back();
        } else {
            h = int(E.size());
            E.emplace_back();
            E.emplace_back();
            C.emplace_back();
            e_rm.push_back(0);
            e_inc.push_back(0);
        }
        E[h] = HE{};
        E[h ^ 1] = HE{};
        e_rm[h >> 1] = 0;
        e_inc[h >> 1] = 0;
        return h;
    }
    int new_face(int site) {
        F.push_back(Face{site, -1});
        f_st.push_back(0);
        f_cnt.push_back(0);
        f_exit.push_back(-1);
        f_entry.push_back(-1);
        S[site].face = int(F.size()) - 1;
        return int(F.size()) - 1;
    }

    // distance to a site; an open segment only sees points over its interior
    static double sdist(const Site& s, Vec2 x) {
        if (s.kind != SK_SEG) return len2(x - s.a);
        Vec2 w = x - s.a;
        double t = dot(w, s.d);
        if (!(t > 0 && t < s.len)) return INF;
        return std::fabs(dot(w, s.n));
    }
    double H(int v, const Site& s) {
        if (v_hs[v] == epoch) return v_h[v];
        double h = V[v].kind == VK_REG ? sdist(s, V[v].p) - V[v].clr : INF;
        v_hs[v] = epoch;
        v_h[v] = h;
        return h;
    }

    static double param_of(const Curve& c, Vec2 x) { return dot(x - c.o, c.d); }
    // H with a segment's slab widened by tol: a vertex just outside it by rounding
    // (its position is only as good as the near-degenerate solve that placed it)
    // is undecided, not out of conflict
    double H_relaxed(int v, const Site& s, double tol) {
        if (s.kind != SK_SEG) return H(v, s);
        Vec2 w = V[v].p - s.a;
        double t = dot(w, s.d);
        if (!(t > -tol && t < s.len + tol)) return INF;
        return std::fabs(dot(w, s.n)) - V[v].clr;
    }

    bool is_endpoint_of(int pt, const Site& seg) const { return seg.pa == pt || seg.pb == pt; }

    // the bisector curve of sites t and s; hint: a point on the wanted piece
    Curve make_curve(int ti, int si, Vec2 hint) const {
        const Site& t = S[ti];
        const Site& s = S[si];
        Curve c;
        if (t.kind != SK_SEG && s.kind != SK_SEG) {
            Vec2 ab = s.a - t.a;
            double l = norm(ab);
            c.kind = CURVE_LINE;
            c.o = (t.a + s.a) * 0.5;
            c.d = perp(ab) / l;
            c.a = 0.5 * l;
            return c;
        }
        if (t.kind != SK_SEG || s.kind != SK_SEG) {
            int pi = t.kind != SK_SEG ? ti : si;
            const Site& p = S[pi];
            const Site& g = t.kind != SK_SEG ? s : t;
            double delta = dot(p.a - g.a, g.n);
            if (!is_endpoint_of(pi, g) && std::fabs(delta) <= 1e-14 * scale) {
                // a point on the segment's line beyond it: next to the segment's
                // slab the segment is as far as its nearer end point
                Vec2 e = norm2(p.a - g.a) < norm2(p.a - g.b) ? g.a : g.b;
                Vec2 ab = e - p.a;
                double l = norm(ab);
                c.kind = CURVE_LINE;
                c.o = (p.a + e) * 0.5;
                c.d = perp(ab) / l;
                c.a = 0.5 * l;
                return c;
            }
            if (is_endpoint_of(pi, g) || delta == 0) {
                c.kind = CURVE_LINEAR;
                c.o = p.a;
                double side = dot(hint - p.a, g.n);
                c.d = side >= 0 ? g.n : -g.n;
                c.c0 = 0;
                c.c1 = 1;
                return c;
            }
            Vec2 nn = delta > 0 ? g.n : -g.n;
            delta = std::fabs(delta);
            c.kind = CURVE_PARABOLA;
            c.o = p.a - nn * delta;
            c.d = g.d;
            c.n = nn;
            c.a = delta;
            return c;
        }
        // two segments
        c.kind = CURVE_LINEAR;
        int shared = -1;
        if (t.pa == s.pa || t.pa == s.pb) shared = t.pa;
        if (t.pb == s.pa || t.pb == s.pb) shared = t.pb;
        double s1 = dot(hint - t.a, t.n) >= 0 ? 1.0 : -1.0;
        double s2 = dot(hint - s.a, s.n) >= 0 ? 1.0 : -1.0;
        Vec2 m1 = t.n * s1, m2 = s.n * s2;
        if (shared >= 0) {
            Vec2 p = S[shared].a;
            Vec2 ot = t.pa == shared ? t.b : t.a;
            Vec2 os = s.pa == shared ? s.b : s.a;
            if (orient_tol(p, ot, os) == 0) {
                // collinear through the shared end point: the common perpendicular
                c.o = p;
                c.d = m1;
                c.c0 = 0;
                c.c1 = 1;
                return c;
            }
        }
        Vec2 nu = m1 - m2;
        double ln = norm(nu);
        // The bisector's direction is perpendicular to m1 - m2, i.e. along m1 + m2
        // (unit vectors): take whichever of the two is larger, so that two nearly
        // collinear segments (m1 ~ m2) still get an accurate direction.
        Vec2 sum = m1 + m2;
        double ls = norm(sum);
        if (shared >= 0 && ls > 1e-300) {
            // through the shared end point, exactly
            Vec2 p = S[shared].a;
            Vec2 dir = ls >= ln ? sum / ls : perp(nu) / ln;
            if (dot(hint - p, dir) < 0) dir = -dir;
            c.o = p;
            c.d = dir;
            c.c0 = 0;
            c.c1 = dot(dir, m1);
            return c;
        }
        if (ln < 1e-300) {
            c.o = hint;
            c.d = t.d;
            c.c0 = dot(hint - t.a, m1);
            c.c1 = 0;
            return c;
        }
        double rhs = dot(t.a, m1) - dot(s.a, m2);
        Vec2 o = hint - nu * ((dot(hint, nu) - rhs) / (ln * ln));
        c.o = o;
        c.d = perp(nu) / ln;
        c.c0 = dot(o - t.a, m1);
        c.c1 = dot(c.d, m1);
        return c;
    }

    // ---------------------------------------------------------------- setup
    // the three far sites sit at an angle no input is likely to align with
    static constexpr double kFarAngle = 1.2345678901234567;
    void init(Vec2 center, double R) {
        for (int k = 0; k < 3; ++k) {
            double th = kFarAngle + (120.0 * k) * M_PI / 180.0;
            Site s;
            s.kind = SK_FAR;
            s.a = center + Vec2(std::cos(th), std::sin(th)) * R;
            S.push_back(s);
        }
        for (int k = 0; k < 3; ++k) new_face(k);
        int v0 = new_vertex(center, R, VK_REG);
        vinf = new_vertex(Vec2(NAN, NAN), INF, VK_INF);
        int out[3], in[3];
        for (int k = 0; k < 3; ++k) {
            int h = new_pair();
            out[k] = h;
            in[k] = h ^ 1;
            int a = k, b = (k + 1) % 3;
            Curve c = make_curve(a, b, center);
            C[h >> 1] = c;
            double th = kFarAngle + (60.0 + 120.0 * k) * M_PI / 180.0;
            Vec2 dir(std::cos(th), std::sin(th));
            E[h].origin = v0;
            E[h].u = param_of(c, center);
            E[h].face = b;
            E[h ^ 1].origin = vinf;
            E[h ^ 1].u = dot(dir, c.d) > 0 ? INF : -INF;
            E[h ^ 1].face = a;
        }
        for (int k = 0; k < 3; ++k) {
            int j = (k + 1) % 3;
            E[out[k]].next = in[j];
            E[in[j]].prev = out[k];
            E[in[j]].next = out[k];
            E[out[k]].prev = in[j];
            F[j].edge = out[k];
        }
        V[v0].edge = out[0];
        V[vinf].edge = in[0];
    }

    // ---------------------------------------------------------------- insertion
    struct Pin {
        int site = -1, vtx = -1;
        bool fresh = false, active = false;
    };
    Pin pins[2];
    bool pin_conn[2] = {false, false};
    std::vector<int> inlist;

    bool inconf(int h) const { return e_inc[h >> 1] == epoch; }
    bool is_in(int v) const { return v_in[v] == epoch; }
    int pin_index(int v) const {
        for (int k = 0; k < 2; ++k)
            if (pins[k].active && !pins[k].fresh && pins[k].vtx == v) return k;
        return -1;
    }
    void touch_face(int f) {
        if (f_st[f] != epoch) {
            f_st[f] = epoch;
            f_cnt[f] = 0;
            f_exit[f] = -1;
            f_entry[f] = -1;
        }
    }
    int& fcnt(int f) {
        touch_face(f);
        return f_cnt[f];
    }
    bool vanish_ok(int f) const {
        int st = F[f].site;
        for (int k = 0; k < 2; ++k)
            if (pins[k].active && !pins[k].fresh && pins[k].site == st) return true;
        return false;
    }

    int face_size(int f) const {
        int h0 = F[f].edge, h = h0, n = 0;
        do {
            ++n;
            fprintf(stderr, "      fv %d kind %d in %d at %g %g\n", E[h].origin, V[E[h].origin].kind, is_in(E[h].origin), V[E[h].origin].p.x, V[E[h].origin].p.y);
            h = E[h].next;
        } while (h != h0 && n < 1000);
        return n;
    }
    // sign of (distance to site s)^2 - clearance^2 at parameter u of curve c
    static double conflict_sign(const Curve& c, const Site& s, double u, double slab_tol = 0) {
        Vec2 x = curve_point(c, u);
        double d2;
        if (s.kind != SK_SEG) {
            d2 = norm2(x - s.a);
        } else {
            Vec2 w = x - s.a;
            double t = dot(w, s.d);
            if (!(t > -slab_tol && t < s.len + slab_tol)) return INF;
            double dn = dot(w, s.n);
            d2 = dn * dn;
        }
        double c2;
        if (c.kind == CURVE_LINE) {
            c2 = c.a * c.a + u * u;
        } else {
            double cl = curve_clearance(c, u);
            c2 = cl * cl;
        }
        return d2 - c2;
    }
    static void quad_roots(double qa, double qb, double qc, double lo, double hi, std::vector<double>& out) {
        // qa u^2 + qb u + qc = 0
        double sc = std::max({std::fabs(qa), std::fabs(qb), std::fabs(qc)});
        if (sc == 0) return;
        if (std::fabs(qa) <= 1e-14 * sc) {
            if (qb != 0) {
                double r = -qc / qb;
                if (r > lo && r < hi) out.push_back(r);
            }
            return;
        }
        double disc = qb * qb - 4 * qa * qc;
        if (disc < 0) return;
        double sq = std::sqrt(disc);
        double q = -0.5 * (qb + (qb >= 0 ? sq : -sq));
        double r1 = q / qa;
        double r2 = q != 0 ? qc / q : r1;
        if (r1 > lo && r1 < hi) out.push_back(r1);
        if (r2 > lo && r2 < hi) out.push_back(r2);
    }
    std::vector<double> roots_, brk_;
    // Parameters in (lo, hi) where the conflict with site s can change along
    // curve c: the roots of (distance to s)^2 = clearance^2 (quadratic in u for
    // every curve kind) and, for a segment, the crossings of its slab boundaries.
    static void conflict_breaks(const Curve& c, const Site& s, double lo, double hi, std::vector<double>& out) {
        const double A = c.a;
        if (s.kind != SK_SEG) {
            Vec2 w = c.o - s.a;
            double wd = dot(w, c.d), ww = dot(w, w);
            if (c.kind == CURVE_LINE) {
                quad_roots(0, 2 * wd, ww - A * A, lo, hi, out);
            } else if (c.kind == CURVE_PARABOLA) {
                double wn = dot(w, c.n);
                quad_roots(1 + wn / A, 2 * wd, ww + A * wn, lo, hi, out);
            } else {
                quad_roots(1 - c.c1 * c.c1, 2 * (wd - c.c0 * c.c1), ww - c.c0 * c.c0, lo, hi, out);
            }
            return;
        }
        double al = dot(c.o - s.a, s.n), be = dot(c.d, s.n);
        double t0 = dot(c.o - s.a, s.d), t1 = dot(c.d, s.d);
        if (c.kind == CURVE_LINE) {
            quad_roots(be * be - 1, 2 * al * be, al * al - A * A, lo, hi, out);
            for (double T : {0.0, s.len}) quad_roots(0, t1, t0 - T, lo, hi, out);
        } else if (c.kind == CURVE_PARABOLA) {
            double ga = dot(c.n, s.n), t2 = dot(c.n, s.d);
            for (double sg : {-1.0, 1.0}) quad_roots(ga + sg, 2 * A * be, 2 * A * al + (ga + sg) * A * A, lo, hi, out);
            for (double T : {0.0, s.len}) quad_roots(t2, 2 * A * t1, 2 * A * (t0 - T) + t2 * A * A, lo, hi, out);
        } else {
            for (double sg : {-1.0, 1.0}) quad_roots(0, be - sg * c.c1, al - sg * c.c0, lo, hi, out);
            for (double T : {0.0, s.len}) quad_roots(0, t1, t0 - T, lo, hi, out);
        }
    }
    // Is the open edge between its vertices entirely in conflict with segment s?
    // If not, returns a parameter in a part that is not (else NaN).
    double edge_gap(int h, const Site& s) {
        const Curve& c = C[h >> 1];
        double lo = std::min(E[h].u, E[h ^ 1].u), hi = std::max(E[h].u, E[h ^ 1].u);
        if (!std::isfinite(lo) || !std::isfinite(hi)) return NAN;
        if (hi - lo <= 1e-12 * scale) return NAN;  // a (nearly) zero-length edge
        roots_.clear();
        conflict_breaks(c, s, lo, hi, roots_);
        // roots at the ends and rounding-level excesses are not a gap
        double margin = 1e-9 * (hi - lo);
        roots_.erase(std::remove_if(roots_.begin(), roots_.end(),
                                    [&](double r) { return r < lo + margin || r > hi - margin; }),
                     roots_.end());
        auto significant = [&](double u, double fm) {
            if (!(fm >= 0)) return false;
            if (fm == INF) return true;
            double cl = curve_clearance(c, u);
            // noise of d^2 - c^2: relative to c^2, and absolute from coordinates of size scale
            return fm > 1e-10 * cl * cl + 1e-13 * cl * scale + 1e-24 * scale * scale + 2 * relax_now * cl * (cl + scale);
        };
        if (roots_.empty()) {
            double m = 0.5 * (lo + hi);
            return significant(m, conflict_sign(c, s, m, relax_now * scale)) ? m : NAN;
        }
        std::sort(roots_.begin(), roots_.end());
        double prev = lo, best = NAN, bestf = -INF;
        roots_.push_back(hi);
        for (double r : roots_) {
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
    std::vector<int> splits;
    // inserts a degree-2 vertex on the edge of half-edge h at parameter u
    int split_edge(int h, double u, std::int8_t kind) {
        const Curve c = C[h >> 1];
        int t = h ^ 1;
        int B = E[t].origin;
        int M = new_vertex(curve_point(c, u), curve_clearance(c, u), kind);
        int h2 = new_pair(), t2 = h2 ^ 1;
        C[h2 >> 1] = c;
        int hn = E[h].next, tp = E[t].prev;
        E[h2] = HE{M, hn, h, E[h].face, u};
        E[t2] = HE{B, t, tp, E[t].face, E[t].u};
        E[hn].prev = h2;
        E[h].next = h2;
        E[tp].next = t2;
        E[t].prev = t2;
        E[t].origin = M;
        E[t].u = u;
        V[M].edge = h2;
        if (V[B].edge == t) V[B].edge = t2;
        return M;
    }
    // removes a degree-2 vertex, joining its two edges (same curve)
    void unsplit(int X) {
        int b = V[X].edge;
        int g = ccw_out(b);
        if (ccw_out(g) != b) return;  // not degree 2 any more
        int a = g ^ 1;
        int B = dest(b);
        int bn = E[b].next, btp = E[b ^ 1].prev;
        E[a].next = bn;
        E[bn].prev = a;
        E[a ^ 1].origin = B;
        E[a ^ 1].u = E[b ^ 1].u;
        E[a ^ 1].prev = btp;
        E[btp].next = a ^ 1;
        if (V[B].edge == (b ^ 1)) V[B].edge = a ^ 1;
        if (F[E[b].face].edge == b) F[E[b].face].edge = a;
        if (F[E[b ^ 1].face].edge == (b ^ 1)) F[E[b ^ 1].face].edge = a ^ 1;
        E[b].face = E[b ^ 1].face = -1;
        E[b].origin = E[b ^ 1].origin = -1;
        free_e.push_back(b & ~1);
        V[X].kind = VK_DEAD;
        free_v.push_back(X);
    }
    bool seg_mode = false;
    bool face_all_in(int f, int v) const {
        int h0 = F[f].edge, h = h0, guard = 0;
        do {
            int u = E[h].origin;
            int k = pin_index(u);
            if (!(u == v || is_in(u) || k >= 0)) return false;
            h = E[h].next;
            if (++guard > 1000000) return false;
        } while (h != h0);
        return true;
    }
    // faces that vanish whole with the segment being inserted (the end point face
    // at a collinear continuation): a gap found on their edges is rounding
    int vanish_face[2] = {-1, -1};
    bool vanishing(int f) const { return f >= 0 && (f == vanish_face[0] || f == vanish_face[1]); }
    bool try_add_seg(int v) {
        const Site& s = S[cur_site];
        if (g_stats_site == cur_site)
            fprintf(stderr, "  try %d at %g %g H %g\n", v, V[v].p.x, V[v].p.y, H(v, s));
        // edges to the tree that are not in conflict all along get a split vertex
        int h0 = V[v].edge, h = h0, guard = 0;
        do {
            int u = dest(h);
            if (is_in(u) && !vanishing(E[h].face) && !vanishing(E[h ^ 1].face)) {
                double us = edge_gap(h, s);
                if (!std::isnan(us)) {
                    if (g_stats_site == cur_site) fprintf(stderr, "    split edge %d to %d at u %g\n", h, u, us);
                    splits.push_back(split_edge(h, us, VK_SPLIT));
                }
            }
            h = ccw_out(h);
            if (++guard > 100000) internal("vertex rotation does not close");
        } while (h != h0);
        int ct = 0, cp[2] = {0, 0};
        h0 = V[v].edge;
        h = h0;
        do {
            int u = dest(h);
            if (is_in(u)) {
                ++ct;
            } else {
                int k = pin_index(u);
                if (k >= 0 && inconf(h)) {
                    if (pin_conn[k]) ++ct;
                    else ++cp[k];
                }
            }
            h = ccw_out(h);
        } while (h != h0);
        if (!inlist.empty() && ct == 0) {
            if (dbg || g_stats_site == cur_site) fprintf(stderr, "   reject %d: not connected to the tree\n", v);
            return false;
        }
        bool cycle = ct >= 2 || cp[0] >= 2 || cp[1] >= 2;
        if (cycle) {
            // only a vanishing end point face may be closed off
            bool ok = false;
            h = h0;
            do {
                int f = E[h].face;
                if (vanish_ok(f) && face_all_in(f, v)) ok = true;
                h = ccw_out(h);
            } while (h != h0);
            if (!ok) {
                if (dbg || g_stats_site == cur_site) {
                    fprintf(stderr, "   reject %d: cycle ct %d cp %d %d\n", v, ct, cp[0], cp[1]);
                    int hh = h0;
                    do {
                        int f = E[hh].face;
                        fprintf(stderr, "     face %d site %d kind %d at %.17g %.17g:", f, F[f].site, S[F[f].site].kind, S[F[f].site].a.x, S[F[f].site].a.y);
                        int g0 = F[f].edge, g = g0, n = 0;
                        do {
                            int w = E[g].origin;
                            fprintf(stderr, " %d%s", w, is_in(w) ? "*" : (pin_index(w) >= 0 ? "p" : ""));
                            g = E[g].next;
                        } while (g != g0 && ++n < 40);
                        fprintf(stderr, "\n");
                        hh = ccw_out(hh);
                    } while (hh != h0);
                }
                return false;
            }
        }
        if (dbg) return false;
        v_in[v] = epoch;
        inlist.push_back(v);
        for (int k = 0; k < 2; ++k)
            if (cp[k] > 0) pin_conn[k] = true;
        return true;
    }
    int cur_site = -1;

    bool try_add(int v) {
        if (is_in(v) || V[v].kind != VK_REG) return false;
        ++stat_try;
        if (seg_mode) return try_add_seg(v);
        int ct = 0, cp[2] = {0, 0};
        int h0 = V[v].edge, h = h0, guard = 0;
        do {
            int u = dest(h);
            if (is_in(u)) {
                ++ct;
            } else {
                int k = pin_index(u);
                if (k >= 0 && inconf(h)) {
                    if (pin_conn[k]) ++ct;
                    else ++cp[k];
                }
            }
            h = ccw_out(h);
            if (++guard > 100000) internal("vertex rotation does not close");
        } while (h != h0);
        bool cycle = ct >= 2 || cp[0] >= 2 || cp[1] >= 2;
        bool full_ok = false;
        auto joined_pin = [&](int u) {
            int k = pin_index(u);
            return k >= 0 && pin_conn[k];
        };
        h = h0;
        do {
            int f = E[h].face;
            int cnt = f_st[f] == epoch ? f_cnt[f] : 0;
            int u1 = dest(h);
            bool c1 = is_in(u1) || (joined_pin(u1) && inconf(h));
            int g = E[h].prev;
            int u2 = E[g].origin;
            bool c2 = is_in(u2) || (joined_pin(u2) && inconf(g));
            if (cnt > 0 && !c1 && !c2) {
                if (dbg) fprintf(stderr, "   reject %d: second run in face %d (site %d) cnt %d\n", v, f, F[f].site, cnt);
                return false;
            }
            if (c1 && c2) {
                if (vanish_ok(f)) full_ok = true;
                else {
                    if (dbg) fprintf(stderr, "   reject %d: face %d full (site %d kind %d vtx %d face-size %d)\n", v, f, F[f].site, S[F[f].site].kind, S[F[f].site].vtx, face_size(f));
                    return false;
                }
            }
            h = ccw_out(h);
        } while (h != h0);
        // pins this vertex connects to join the tree: their conflict occurrences
        // must then continue the runs of their faces
        auto on_v = [&](int f) {
            int hh = h0;
            do {
                if (E[hh].face == f) return true;
                hh = ccw_out(hh);
            } while (hh != h0);
            return false;
        };
        for (int k = 0; k < 2; ++k) {
            if (cp[k] == 0) continue;
            int p = pins[k].vtx, g0 = V[p].edge, g = g0;
            do {
                int g2 = ccw_out(g);
                bool a = inconf(g), b = inconf(g2);
                if (a || b) {
                    int f = E[g].face;
                    int cnt = (f_st[f] == epoch ? f_cnt[f] : 0) + (on_v(f) ? 1 : 0);
                    bool ca = a && (is_in(dest(g)) || dest(g) == v);
                    bool cb = b && (is_in(dest(g2)) || dest(g2) == v);
                    if (cnt > 0 && !ca && !cb) {
                        if (dbg) fprintf(stderr, "   reject %d: pin run apart in face %d (site %d)\n", v, f, F[f].site);
                        return false;
                    }
                    if (ca && cb) {
                        if (vanish_ok(f)) full_ok = true;
                        else return false;
                    }
                }
                g = g2;
            } while (g != g0);
        }
        if (cycle && !full_ok) {
            if (dbg) fprintf(stderr, "   reject %d: cycle ct %d cp %d %d\n", v, ct, cp[0], cp[1]);
            return false;
        }
        if (dbg) return false;
        v_in[v] = epoch;
        inlist.push_back(v);
        h = h0;
        do {
            ++fcnt(E[h].face);
            h = ccw_out(h);
        } while (h != h0);
        for (int k = 0; k < 2; ++k) {
            if (cp[k] == 0) continue;
            pin_conn[k] = true;
            int p = pins[k].vtx, g0 = V[p].edge, g = g0;
            do {
                int g2 = ccw_out(g);
                if (inconf(g) || inconf(g2)) ++fcnt(E[g].face);
                g = g2;
            } while (g != g0);
        }
        return true;
    }

    // grows the conflict tree of site si from the candidate seeds
    void grow(int si) {
        const Site& s = S[si];
        std::sort(seeds.begin(), seeds.end());
        inlist.clear();
        using QE = std::pair<double, int>;
        std::priority_queue<QE, std::vector<QE>, std::greater<QE>> pq;
        bool started = false;
        for (auto& sd : seeds) {
            if (try_add(sd.second)) {
                started = true;
                break;
            }
        }
        if (!started) {
            if (g_stats)
                for (auto& sd : seeds) {
                    int v = sd.second;
                    fprintf(stderr, "seed %d H %g at %g %g clr %g kind %d\n", v, sd.first, V[v].p.x, V[v].p.y, V[v].clr, V[v].kind);
                    int h0 = V[v].edge, h = h0;
                    do {
                        int u = dest(h), g = E[h].prev;
                        fprintf(stderr, "   out %d -> %d (in %d pin %d inc %d) face %d site %d cnt %d | prev from %d inc %d\n", h, u, is_in(u), pin_index(u), inconf(h), E[h].face, F[E[h].face].site, f_st[E[h].face]==epoch?f_cnt[E[h].face]:0, E[g].origin, inconf(g));
                        h = ccw_out(h);
                    } while (h != h0);
                }
            internal("no seed vertex for site " + std::to_string(si));
        }
        auto push_nb = [&](int v) {
            int h0 = V[v].edge, h = h0;
            do {
                int u = dest(h);
                if (!is_in(u) && V[u].kind == VK_REG) {
                    double hu = H(u, s);
                    if (hu < 0) pq.push({hu, u});
                }
                h = ccw_out(h);
            } while (h != h0);
        };
        push_nb(inlist[0]);
        drain(pq, push_nb, si);
    }
    // > 0 while growing with relaxed conflict tests (see grow_from)
    double relax_now = 0;
    // grows from inlist[idx..]; relax > 0 also takes vertices whose conflict is
    // within relax * (clearance + scale) of undecided, with the segment's slab
    // widened by as much (and edge gaps that small ignored)
    void grow_from(std::size_t idx, double relax = 0) {
        const Site& s = S[cur_site];
        relax_now = relax;
        using QE = std::pair<double, int>;
        std::priority_queue<QE, std::vector<QE>, std::greater<QE>> pq;
        auto push_nb = [&](int v) {
            int h0 = V[v].edge, h = h0;
            do {
                int u = dest(h);
                if (!is_in(u) && V[u].kind == VK_REG) {
                    double tol = relax * (V[u].clr + scale);
                    double hu = relax > 0 ? H_relaxed(u, s, tol) : H(u, s);
                    if (hu < tol) pq.push({hu, u});
                }
                h = ccw_out(h);
            } while (h != h0);
        };
        std::size_t n = inlist.size();
        for (std::size_t i = idx; i < n; ++i) push_nb(inlist[i]);
        drain(pq, push_nb, cur_site);
        relax_now = 0;
    }
    template <class PQ, class PN>
    void drain(PQ& pq, PN& push_nb, int si) {
        const Site& s = S[si];
        while (!pq.empty()) {
            int v = pq.top().second;
            pq_h_top = pq.top().first;
            pq.pop();
            if (is_in(v)) continue;
            if (try_add(v)) push_nb(v);
            else if (g_validate && pq_h_top < -1e-7) rejected.push_back(v);
        }
        if (g_validate)
            for (int v : rejected)
                if (!is_in(v)) {
                    fprintf(stderr, "site %d: rejected vertex %d H %g at %g %g\n", si, v, H(v, s), V[v].p.x, V[v].p.y);
                    dbg = true;
                    try_add(v);
                    dbg = false;
                }
        rejected.clear();
    }
    template <class Q>
    static const typename Q::container_type& pq_container(const Q& q) {
        struct Hack : Q {
            static const typename Q::container_type& get(const Q& q) { return q.*(&Hack::c); }
        };
        return Hack::get(q);
    }

    double solve_on_edge(int h, const Site& s, bool lo_is_pin) {
        const Curve& c = C[h >> 1];
        double lo = E[h].u, hi = E[h ^ 1].u;
        // On an edge of an end point's face the segment wins exactly inside its
        // slab, so the new vertex is where the edge crosses the end point's
        // perpendicular: solve that (well conditioned) instead of the tangency.
        int slab_end = -1;
        if (s.kind == SK_SEG) {
            int fa = F[E[h].face].site, fb = F[E[h ^ 1].face].site;
            if (fa == s.pa || fb == s.pa) slab_end = 0;
            else if (fa == s.pb || fb == s.pb) slab_end = 1;
        }
        // sign of (distance to s)^2 - clearance^2: no cancellation at tangencies
        auto f = [&](double u) {
            if (slab_end >= 0) {
                double t = dot(curve_point(c, u) - s.a, s.d);
                return slab_end == 0 ? -t : t - s.len;
            }
            Vec2 x = curve_point(c, u);
            double d2;
            if (s.kind != SK_SEG) {
                d2 = norm2(x - s.a);
            } else {
                Vec2 w = x - s.a;
                double t = dot(w, s.d);
                if (!(t > 0 && t < s.len)) return INF;
                double dn = dot(w, s.n);
                d2 = dn * dn;
            }
            double c2;
            if (c.kind == CURVE_LINE) {
                c2 = c.a * c.a + u * u;
            } else {
                double cl = curve_clearance(c, u);
                c2 = cl * cl;
            }
            return d2 - c2;
        };
        (void)lo_is_pin;
        if (!std::isfinite(hi)) {
            double sg = hi > 0 ? 1.0 : -1.0;
            double step = std::max(scale, std::fabs(lo));
            double x = lo + sg * step;
            for (int i = 0; i < 200 && f(x) < 0; ++i) {
                step *= 2;
                x = lo + sg * step;
            }
            hi = x;
        }
        if (s.kind != SK_SEG && c.kind == CURVE_LINE) {
            Vec2 w = c.o - s.a;
            double den = 2 * dot(c.d, w);
            double u = (c.a * c.a - dot(w, w)) / den;
            if (std::isfinite(u) && u >= std::min(lo, hi) && u <= std::max(lo, hi)) return u;
        }
        // The conflict part of the edge starts at its origin; the new vertex is
        // where it first ends. f can change sign several times on one edge (a
        // parabola leaving and re-entering the segment's slab, a vertex that is
        // exactly undecided at the far end), so bracket the first change between
        // the breakpoints before refining: a plain bracketed solve may converge
        // to a later one, which puts the new vertex on the wrong side.
        {
            brk_.clear();
            const double a = lo, b = hi;
            conflict_breaks(c, s, std::min(a, b), std::max(a, b), brk_);
            std::sort(brk_.begin(), brk_.end());
            if (b < a) std::reverse(brk_.begin(), brk_.end());
            brk_.push_back(b);
            double prev = a, prev_mid = a;
            for (double r : brk_) {
                double m = 0.5 * (prev + r);
                if (m != prev && m != r && !(f(m) < 0)) {
                    lo = prev_mid;
                    hi = m;
                    // the breakpoint prev is the crossing to within its rounding:
                    // refine from a tight bracket around it when that holds
                    if (prev != a) {
                        double dl = 1e-9 * (std::fabs(prev) + scale) * (r > prev ? 1.0 : -1.0);
                        double l2 = prev - dl, h2 = prev + dl;
                        if ((l2 - lo) * (h2 - l2) > 0 && (hi - h2) * (h2 - l2) > 0 && f(l2) < 0 && !(f(h2) < 0)) {
                            lo = l2;
                            hi = h2;
                        }
                    }
                    break;
                }
                prev_mid = m;
                prev = r;
            }
            if (prev == b) lo = prev_mid;  // in conflict all along: the far end
        }
        // Illinois regula falsi on the smooth part, bisection when it stalls or
        // meets the jump at a segment's slab boundary
        const double tol = 1e-18 * scale;
        double flo = f(lo), fhi = f(hi);
        if (!(flo < 0)) flo = -1e-300;
        if (!(fhi >= 0)) fhi = 0;
        int side = 0;
        for (int it = 0; it < 200; ++it) {
            ++stat_iter;
            double w = std::fabs(hi - lo);
            if (w <= 2.3e-16 * (std::fabs(lo) + std::fabs(hi)) + tol) break;
            double m;
            if (std::isfinite(fhi) && (it % 4) != 3 && fhi - flo > 0) {
                m = lo + (hi - lo) * (-flo / (fhi - flo));
                double lo_ = std::min(lo, hi), hi_ = std::max(lo, hi);
                if (!(m > lo_ && m < hi_)) m = 0.5 * (lo + hi);
            } else {
                m = 0.5 * (lo + hi);
            }
            if (m == lo || m == hi) {
                m = 0.5 * (lo + hi);
                if (m == lo || m == hi) break;
            }
            double fm = f(m);
            if (fm < 0) {
                lo = m;
                flo = fm;
                if (side == -1 && std::isfinite(fhi)) fhi *= 0.5;
                side = -1;
            } else {
                hi = m;
                fhi = fm;
                if (side == 1) flo *= 0.5;
                side = 1;
            }
        }
        return 0.5 * (lo + hi);
    }

    void set_exit(int f, int he) {
        touch_face(f);
        if (f_exit[f] >= 0 && f_exit[f] != he)
            internal("face " + std::to_string(f) + " split twice (exit); site " + std::to_string(F[f].site) +
                     " pins " + std::to_string(pins[0].active) + std::to_string(pins[0].fresh) + std::to_string(pin_conn[0]) +
                     std::to_string(pins[1].active) + std::to_string(pins[1].fresh) + std::to_string(pin_conn[1]) +
                     " in " + std::to_string(inlist.size()));
        f_exit[f] = he;
    }
    void set_entry(int f, int he) {
        touch_face(f);
        if (f_entry[f] >= 0 && f_entry[f] != he) internal("face " + std::to_string(f) + " split twice (entry)");
        f_entry[f] = he;
    }

    // Replaces the conflict tree (inlist + pins) by the new face of site si.
    std::vector<int> faces, removed, cuts, fnew;
    std::vector<std::pair<int, double>> sol;
    std::vector<std::pair<double, int>> seeds;
    std::vector<std::pair<double, int>> pqv;
    struct Gap {
        int f, ex, en, via;
    };
    std::vector<Gap> gaps;
    std::vector<int> exits;
    void rebuild(int si) {
        removed.clear();
        cuts.clear();
        fnew.clear();
        gaps.clear();
        exits.clear();
        // removed edges (both ends in conflict) and cut edges (one end)
        for (int v : inlist) {
            int h0 = V[v].edge, h = h0;
            do {
                int u = dest(h);
                if (is_in(u) || (pin_index(u) >= 0 && inconf(h))) {
                    if (e_rm[h >> 1] != epoch) {
                        e_rm[h >> 1] = epoch;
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
            int p = pins[k].vtx, h0 = V[p].edge, h = h0;
            do {
                if (inconf(h) && !is_in(dest(h))) cuts.push_back(h);
                h = ccw_out(h);
            } while (h != h0);
        }
        // exits at pinned end points: the edge arriving intact before an edge in conflict
        for (int k = 0; k < 2; ++k) {
            if (!pins[k].active || pins[k].fresh) continue;
            int p = pins[k].vtx, h0 = V[p].edge, h = h0;
            do {
                int h2 = ccw_out(h);
                if (inconf(h) && !inconf(h2)) exits.push_back(E[h].prev);
                h = h2;
            } while (h != h0);
        }
        // new vertices on the cut edges
        const Site& s = S[si];
        sol.resize(cuts.size());
        for (std::size_t i = 0; i < cuts.size(); ++i) {
            int h = cuts[i];
            sol[i] = {h, solve_on_edge(h, s, !is_in(E[h].origin))};
            ++stat_cut;
        }
        for (auto& [h, u] : sol) {
            const Curve& c = C[h >> 1];
            int x = new_vertex(curve_point(c, u), curve_clearance(c, u), VK_REG);
            E[h].origin = x;
            E[h].u = u;
            V[x].edge = h;
            exits.push_back(h ^ 1);
        }
        // each exit opens a gap in its face that the next surviving half-edge closes
        for (int ex : exits) {
            int n = E[ex].next, guard = 0, via = -1;
            int fsite = F[E[ex].face].site;
            while (e_rm[n >> 1] == epoch) {
                // a segment's face keeps its pinned end point even when the edges on
                // both sides of it go (a collinear continuation)
                int o = dest(n);
                if (S[fsite].kind == SK_SEG && pin_index(o) >= 0) {
                    int ps = pins[pin_index(o)].site;
                    if (S[fsite].pa == ps || S[fsite].pb == ps) via = o;
                }
                n = E[n].next;
                if (++guard > 10000000) internal("gap walk does not end");
            }
            if (via >= 0 && (E[n].origin == via || dest(ex) == via)) via = -1;
            gaps.push_back({E[ex].face, ex, n, via});
        }
        // a fresh end point goes into the gap of its face that straddles the segment
        int fresh_gap[2] = {-1, -1};
        for (int k = 0; k < 2; ++k) {
            if (!pins[k].active || !pins[k].fresh) continue;
            int f = S[pins[k].site].face;
            Vec2 pp = S[pins[k].site].a;
            double best = INF;
            for (std::size_t g = 0; g < gaps.size(); ++g) {
                if (gaps[g].f != f) continue;
                Vec2 A = V[dest(gaps[g].ex)].p, Bp = V[E[gaps[g].en].origin].p;
                double sa = dot(A - pp, s.n), sb = dot(Bp - pp, s.n);
                double score = (sa * sb < 0 ? 0 : 1e300) + norm(A - pp) + norm(Bp - pp);
                if (score < best) {
                    best = score;
                    fresh_gap[k] = int(g);
                }
            }
            if (fresh_gap[k] < 0) internal("no gap for the fresh end point of site " + std::to_string(si));
        }
        int fn = new_face(si);
        for (std::size_t g = 0; g < gaps.size(); ++g) {
            int f = gaps[g].f, ex = gaps[g].ex, en = gaps[g].en;
            int A = dest(ex), B = E[en].origin;
            int fsite = F[f].site;
            int fk = fresh_gap[0] == int(g) ? 0 : (fresh_gap[1] == int(g) ? 1 : -1);
            if (fk >= 0 || gaps[g].via >= 0) {
                int P;
                if (fk >= 0) {
                    P = new_vertex(S[fsite].a, 0.0, VK_END);
                    pins[fk].vtx = P;
                    S[fsite].vtx = P;
                } else {
                    P = gaps[g].via;
                }
                int n1 = new_pair(), n2 = new_pair();
                C[n1 >> 1] = make_curve(fsite, si, V[A].p);
                C[n2 >> 1] = make_curve(fsite, si, V[B].p);
                E[n1] = HE{A, n2, ex, f, param_of(C[n1 >> 1], V[A].p)};
                E[n1 ^ 1] = HE{P, -1, n2 ^ 1, fn, param_of(C[n1 >> 1], V[P].p)};
                E[n2] = HE{P, en, n1, f, param_of(C[n2 >> 1], V[P].p)};
                E[n2 ^ 1] = HE{B, n1 ^ 1, -1, fn, param_of(C[n2 >> 1], V[B].p)};
                E[ex].next = n1;
                E[en].prev = n2;
                F[f].edge = n1;
                V[P].edge = n2;
                v_tmp[P] = n1 ^ 1;
                v_tmp[B] = n2 ^ 1;
                fnew.push_back(n1 ^ 1);
                fnew.push_back(n2 ^ 1);
            } else {
                int n = new_pair();
                Vec2 hint = V[A].clr >= V[B].clr ? V[A].p : V[B].p;
                C[n >> 1] = make_curve(fsite, si, hint);
                const Curve& c = C[n >> 1];
                E[n] = HE{A, en, ex, f, param_of(c, V[A].p)};
                E[n ^ 1] = HE{B, -1, -1, fn, param_of(c, V[B].p)};
                E[ex].next = n;
                E[en].prev = n;
                F[f].edge = n;
                v_tmp[B] = n ^ 1;
                fnew.push_back(n ^ 1);
            }
        }
        if (fnew.empty()) internal("new site has an empty face");
        for (int t : fnew) {
            if (E[t].next >= 0) continue;  // inside the fresh end point chain
            int A = dest(t);
            int nx = v_tmp[A];
            E[t].next = nx;
            E[nx].prev = t;
        }
        F[fn].edge = fnew[0];
        {
            // the new face must be one cycle
            std::size_t cnt = 0;
            int h = fnew[0];
            do {
                ++cnt;
                h = E[h].next;
            } while (h != fnew[0] && cnt <= fnew.size());
            if (cnt != fnew.size())
                internal("new face of site " + std::to_string(si) + " is not one cycle (" + std::to_string(cnt) +
                         " of " + std::to_string(fnew.size()) + ")");
        }
        for (int k = 0; k < 2; ++k)
            if (pins[k].active && !pins[k].fresh) V[pins[k].vtx].edge = v_tmp[pins[k].vtx];
        for (auto& g : gaps)
            if (g.via >= 0) V[g.via].edge = E[g.ex].next ^ 1;  // p -> A in the new face
        // a pinned end point must still have a live edge out of it (the new face's
        // boundary passes through it); when no gap ended there, take it from the face
        for (int k = 0; k < 2; ++k) {
            if (!pins[k].active || pins[k].fresh) continue;
            int p = pins[k].vtx, he = V[p].edge;
            if (he >= 0 && E[he].origin == p && e_rm[he >> 1] != epoch && E[he].face >= 0) continue;
            int found = -1;
            for (int t : fnew) {
                if (E[t].origin == p) found = t;
                else if (E[t ^ 1].origin == p) found = t ^ 1;
                if (found >= 0) break;
            }
            if (found < 0) internal("end point of segment " + std::to_string(si) + " lost its edges");
            V[p].edge = found;
        }
        // faces left without a boundary vanish
        for (int h : removed) {
            for (int hh : {h, h ^ 1}) {
                int f = E[hh].face;
                if (f >= 0 && F[f].edge >= 0 && e_rm[F[f].edge >> 1] == epoch) {
                    F[f].edge = -1;
                    S[F[f].site].face = -1;
                }
            }
        }
        for (int h : removed) {
            E[h].face = E[h ^ 1].face = -1;
            E[h].origin = E[h ^ 1].origin = -1;
            free_e.push_back(h & ~1);
        }
        for (int v : inlist) {
            V[v].kind = VK_DEAD;
            free_v.push_back(v);
        }
        for (int x : splits)
            if (V[x].kind == VK_SPLIT) unsplit(x);
        splits.clear();
    }

    int walk_nearest(Vec2 q, int start) {
        int c = start;
        double bd = norm2(q - S[c].a);
        for (int guard = 0; guard < 10000000; ++guard) {
            int best = c;
            int f = S[c].face;
            int h0 = F[f].edge, h = h0;
            do {
                int o = F[E[h ^ 1].face].site;
                double d = norm2(q - S[o].a);
                if (d < bd) {
                    bd = d;
                    best = o;
                }
                h = E[h].next;
            } while (h != h0);
            if (best == c) return c;
            c = best;
            ++stat_walk;
        }
        return c;
    }

    void insert_point(int si) {
        ++epoch;
        seg_mode = false;
        cur_site = si;
        pins[0] = pins[1] = Pin{};
        pin_conn[0] = pin_conn[1] = false;
        Vec2 q = S[si].a;
        int nb = walk_nearest(q, last_site);
        seeds.clear();
        int f = S[nb].face, h0 = F[f].edge, h = h0;
        do {
            int v = E[h].origin;
            if (V[v].kind == VK_REG) seeds.push_back({H(v, S[si]), v});
            h = E[h].next;
        } while (h != h0);
        grow(si);
        rebuild(si);
        last_site = si;
    }

    // angular order of segment directions around point site p
    bool ccw_less(Vec2 p, Vec2 u, Vec2 v) const {
        auto half = [&](Vec2 w) { return (w.y > p.y || (w.y == p.y && w.x > p.x)) ? 0 : 1; };
        int hu = half(u), hv = half(v);
        if (hu != hv) return hu < hv;
        return orient2d(p, u, v) > 0;
    }
    Vec2 other_end(int seg, int pt) const { return S[seg].pa == pt ? S[seg].b : S[seg].a; }

    void insert_segment(int si) {
        ++epoch;
        seg_mode = true;
        cur_site = si;
        auto tseg0 = std::chrono::steady_clock::now();
        pin_conn[0] = pin_conn[1] = false;
        Site& s = S[si];
        seeds.clear();
        vanish_face[0] = vanish_face[1] = -1;
        int pos_at[2] = {0, 0};
        for (int k = 0; k < 2; ++k) {
            int e = k == 0 ? s.pa : s.pb;
            Pin& pn = pins[k];
            pn = Pin{e, S[e].vtx, S[e].vtx < 0, true};
            Vec2 p = S[e].a;
            Vec2 dirS = k == 0 ? s.d : -s.d;
            Vec2 endS = other_end(si, e);
            auto& inc = S[e].inc;
            int m = int(inc.size());
            int pos = 0;
            while (pos < m && ccw_less(p, other_end(inc[pos], e), endS)) ++pos;
            pos_at[k] = pos;
            if (pn.fresh) {
                int f = S[e].face;
                if (f < 0) internal("end point without a face");
                int h0 = F[f].edge, h = h0;
                do {
                    int v = E[h].origin;
                    if (V[v].kind == VK_REG) seeds.push_back({H(v, s), v});
                    h = E[h].next;
                } while (h != h0);
                continue;
            }
            int si_ = inc[(pos - 1 + m) % m], sj = inc[pos % m];
            Vec2 ei = other_end(si_, e), ej = other_end(sj, e);
            int fi = S[si_].face, fj = S[sj].face;
            int ha = -1;
            int p_v = pn.vtx, h0 = V[p_v].edge, h = h0;
            do {
                if (E[h ^ 1].face == fi) ha = h;
                h = ccw_out(h);
            } while (h != h0);
            if (ha < 0) internal("segment face missing at an end point");
            bool le180 = si_ != sj && orient_tol(p, ei, ej) >= 0;
            std::vector<int> ic;
            if (le180) {
                if (E[ha].face != fj) internal("end point bisector mismatch");
                ic.push_back(ha);
            } else {
                int hb = ccw_out(ha);
                if (E[hb].face != fj) internal("end point separator mismatch");
                if (orient_tol(p, ei, endS) >= 0) ic.push_back(ha);
                if (orient_tol(p, endS, ej) >= 0) ic.push_back(hb);
                if (ic.empty()) internal("no end point edge in conflict");
            }
            if (g_stats && g_stats_site == si) {
                fprintf(stderr, "seg %d end %d at %.17g %.17g other %.17g %.17g le180 %d m %d ic %zu\n", si, k, p.x, p.y, endS.x, endS.y, le180, m, ic.size());
                for (int q2 : inc) fprintf(stderr, "   inc %d other %.17g %.17g\n", q2, other_end(q2, e).x, other_end(q2, e).y);
                int hh = h0;
                do {
                    fprintf(stderr, "   out %d -> %d at %g %g faces %d/%d curve %d\n", hh, dest(hh), V[dest(hh)].p.x, V[dest(hh)].p.y, F[E[hh].face].site, F[E[hh^1].face].site, C[hh>>1].kind);
                    hh = ccw_out(hh);
                } while (hh != h0);
            }
            for (int hc : ic) {
                e_inc[hc >> 1] = epoch;
                int w = dest(hc);
                if (V[w].kind != VK_REG) continue;
                double hw = H(w, s);
                Vec2 r = V[w].p - p;
                double t = dot(r, dirS);
                if (g_stats && g_stats_site == si)
                    fprintf(stderr, "force? w %d hw %g t %.6g r %.6g o-q %.3g %.3g d %.17g %.17g ddotS %.6g kind %d\n", w, hw, t, norm(r), C[hc>>1].o.x-p.x, C[hc>>1].o.y-p.y, C[hc>>1].d.x, C[hc>>1].d.y, dot(C[hc>>1].d, dirS), C[hc>>1].kind);
                if (hw >= 0 && t > -(1e-9 * norm(r) + 1e-12 * scale) && t < s.len) {
                    hw = -1e-300;
                    v_h[w] = hw;
                }
                seeds.push_back({hw, w});
            }
            // A collinear continuation of a segment already at p: p's own face lies
            // wholly in the closed slab of s (beyond the old segment's end), so it
            // vanishes. Its vertices on the perpendicular through p are exactly
            // undecided (rounding puts them on either side): decide them in.
            bool continues = false;
            for (int g : inc)
                if (orient_tol(p, other_end(g, e), endS) == 0) continues = true;
            int pf = S[e].face;
            if (continues && pf >= 0) {
                vanish_face[k] = pf;
                int g0 = F[pf].edge, g = g0;
                do {
                    int w = E[g].origin;
                    if (V[w].kind == VK_REG && H(w, s) >= 0) {
                        v_h[w] = -1e-300;
                        seeds.push_back({-1e-300, w});
                    }
                    g = E[g].next;
                } while (g != g0);
            }
        }
        auto tg0 = std::chrono::steady_clock::now();
        grow(si);
        auto tg1 = std::chrono::steady_clock::now();
        if (g_stats && g_stats_site == si)
            for (int k = 0; k < 2; ++k) {
                int f = S[pins[k].site].face;
                fprintf(stderr, "pin %d site %d vtx %d face %d\n", k, pins[k].site, pins[k].vtx, f);
                if (f >= 0) {
                    int h0 = F[f].edge, h = h0;
                    do {
                        int v = E[h].origin;
                        fprintf(stderr, "   fv %d kind %d in %d H %g at %.17g %.17g other %d\n", v, V[v].kind, is_in(v),
                                V[v].kind == VK_REG ? H(v, s) : 0.0, V[v].p.x, V[v].p.y, F[E[h ^ 1].face].site);
                        h = E[h].next;
                    } while (h != h0);
                }
            }
        t_grow += std::chrono::duration<double>(tg1 - tg0).count();
        t_pre += std::chrono::duration<double>(tg0 - tseg0).count();
        if (g_stats)
            for (int k = 0; k < 2; ++k)
                if (!pins[k].fresh && !pin_conn[k]) {
                    int p_v = pins[k].vtx, h0 = V[p_v].edge, h = h0;
                    fprintf(stderr, "pin %d (site %d) not joined; seg %d in %zu\n", k, pins[k].site, si, inlist.size());
                    for (int iv : inlist) {
                        int g0 = V[iv].edge, g = g0;
                        do {
                            int u = dest(g);
                            fprintf(stderr, "  IN %d nb %d kind %d at %.17g %.17g clr %.17g H %g faces %d|%d\n", iv, u, V[u].kind, V[u].p.x, V[u].p.y, V[u].clr,
                                    V[u].kind == VK_REG ? H(u, s) : 0.0, F[E[g].face].site, F[E[g ^ 1].face].site);
                            g = ccw_out(g);
                        } while (g != g0);
                    }
                    do {
                        int w = dest(h);
                        fprintf(stderr, "  edge %d inc %d -> %d kind %d H %g in %d at %g %g\n", h, inconf(h), w, V[w].kind,
                                V[w].kind == VK_REG ? H(w, s) : 0.0, is_in(w), V[w].p.x, V[w].p.y);
                        dbg = true;
                        try_add(w);
                        dbg = false;
                        h = ccw_out(h);
                    } while (h != h0);
                }
        for (int k = 0; k < 2; ++k) {
            if (pins[k].fresh || pin_conn[k]) continue;
            // undecided (near-degenerate) vertices may be what links the pin to the tree
            for (double relax : {1e-12, 1e-9, 1e-7}) {
                if (pin_conn[k]) break;
                grow_from(0, relax);
            }
        }
        for (int k = 0; k < 2; ++k) {
            if (pins[k].fresh || pin_conn[k]) continue;
            // a pinned end point must join the tree: try the far ends of its edges in conflict
            int p_v = pins[k].vtx, h0 = V[p_v].edge, h = h0;
            do {
                int w = dest(h);
                if (inconf(h) && !is_in(w) && V[w].kind == VK_REG && try_add(w)) {
                    std::size_t done = inlist.size() - 1;
                    grow_from(done);
                    break;
                }
                h = ccw_out(h);
            } while (h != h0);
            if (!pin_conn[k]) internal("end point of segment " + std::to_string(si) + " is not reached by its conflict tree");
        }
        for (int k = 0; k < 2; ++k)
            if (pins[k].fresh) {
                int f = S[pins[k].site].face;
                bool any = false;
                int h0 = F[f].edge, h = h0;
                do {
                    if (is_in(E[h].origin)) any = true;
                    h = E[h].next;
                } while (h != h0);
                if (!any) internal("end point face of segment " + std::to_string(si) + " not in conflict");
            }
        auto tr0 = std::chrono::steady_clock::now();
        rebuild(si);
        t_rebuild += std::chrono::duration<double>(std::chrono::steady_clock::now() - tr0).count();
        for (int k = 0; k < 2; ++k) {
            int e = pins[k].site;
            auto& inc = S[e].inc;
            inc.insert(inc.begin() + pos_at[k], si);
        }
    }

    // debugging aid: topology and local geometry after an insertion
    double closed_dist(const Site& s, Vec2 x) const {
        if (s.kind != SK_SEG) return len2(x - s.a);
        Vec2 w = x - s.a;
        double t = std::clamp(dot(w, s.d), 0.0, s.len);
        return len2(x - (s.a + s.d * t));
    }
    void validate(const char* when, int si) {
        {
            // every face is one boundary cycle holding all of its half-edges
            std::vector<int> cnt(F.size(), 0);
            for (std::size_t h = 0; h < E.size(); ++h)
                if (E[h].face >= 0) ++cnt[E[h].face];
            for (std::size_t f = 0; f < F.size(); ++f) {
                if (F[f].edge < 0) continue;
                int g0 = F[f].edge, g = g0, n = 0;
                do {
                    ++n;
                    g = E[g].next;
                } while (g != g0 && n <= cnt[f]);
                if (n != cnt[f])
                    internal(std::string("validate after ") + when + " " + std::to_string(si) + ": face " +
                             std::to_string(f) + " (site " + std::to_string(F[f].site) + ") is in pieces");
            }
        }
        for (std::size_t v = 0; v < V.size(); ++v) {
            if (V[v].kind == VK_DEAD || V[v].kind == VK_INF) continue;
            int h0 = V[v].edge;
            if (h0 < 0 || E[h0].origin != int(v) || E[h0].face < 0)
                internal(std::string("validate after ") + when + " " + std::to_string(si) + ": vertex " +
                         std::to_string(v) + " (kind " + std::to_string(V[v].kind) + ") has a stale edge");
        }
        for (std::size_t h = 0; h < E.size(); ++h) {
            if (E[h].face < 0) continue;
            auto bad = [&](const std::string& w) {
                internal(std::string("validate after ") + when + " " + std::to_string(si) + ": half-edge " +
                         std::to_string(h) + ": " + w);
            };
            if (E[E[h].next].prev != int(h)) bad("next/prev");
            if (E[E[h].next].face != E[h].face) bad("next face");
            if (E[E[h].next].origin != dest(int(h))) bad("next origin");
            if (F[E[h].face].edge < 0) bad("dead face");
            int v = E[h].origin;
            if (V[v].kind == VK_DEAD) bad("dead origin");
            if (V[v].kind == VK_REG) {
                double dd = closed_dist(S[F[E[h].face].site], V[v].p);
                if (std::fabs(dd - V[v].clr) > 1e-6 * scale)
                    bad("vertex " + std::to_string(v) + " clearance " + std::to_string(V[v].clr) + " but site " +
                        std::to_string(F[E[h].face].site) + " at " + std::to_string(dd));
            }
            // sidedness: just left of the edge's middle, the left face's site is
            // not farther than the right face's (open distances)
            double u0 = E[h].u, u1 = E[h ^ 1].u;
            if (std::isfinite(u0) && std::isfinite(u1) && std::fabs(u1 - u0) > 1e-7 * scale &&
                S[F[E[h].face].site].kind != SK_FAR && S[F[E[h ^ 1].face].site].kind != SK_FAR) {
                const Curve& c = C[h >> 1];
                double um = 0.5 * (u0 + u1), du = 1e-3 * (u1 - u0);
                Vec2 x = curve_point(c, um), tg = curve_point(c, um + du) - curve_point(c, um - du);
                double off = 1e-4 * std::min(std::fabs(u1 - u0), curve_clearance(c, um));
                Vec2 probe = x + perp(tg) * (off / norm(tg));
                if (curve_clearance(c, um) > 10 * scale) continue;  // near the emulated infinity
                double dl = sdist(S[F[E[h].face].site], probe), dr = sdist(S[F[E[h ^ 1].face].site], probe);
                if (dl > dr + 1e-9 * scale)
                    bad("wrong side: left site " + std::to_string(F[E[h].face].site) + " at " + std::to_string(dl) +
                        ", right site " + std::to_string(F[E[h ^ 1].face].site) + " at " + std::to_string(dr));
            }
        }
    }

    // ---------------------------------------------------------------- finishing
    void split_apexes() {
        std::size_t npairs = E.size() / 2;
        for (std::size_t k = 0; k < npairs; ++k) {
            int h = int(2 * k);
            if (E[h].face < 0) continue;
            const Curve c = C[k];
            if (c.kind == CURVE_LINEAR) continue;
            double u0 = E[h].u, u1 = E[h ^ 1].u;
            double lo = std::min(u0, u1), hi = std::max(u0, u1);
            double tol = 1e-12 * std::max(scale, c.a);
            if (!(lo < -tol && hi > tol)) continue;
            int t = h ^ 1;
            int A = E[h].origin, B = E[t].origin;
            int M = new_vertex(curve_point(c, 0.0), curve_clearance(c, 0.0), VK_APEX);
            int h2 = new_pair(), t2 = h2 ^ 1;
            C[h2 >> 1] = c;
            int hn = E[h].next, tp = E[t].prev;
            E[h2] = HE{M, hn, h, E[h].face, 0.0};
            E[t2] = HE{B, t, tp, E[t].face, E[t].u};
            E[hn].prev = h2;
            E[h].next = h2;
            E[tp].next = t2;
            E[t].prev = t2;
            E[t].origin = M;
            E[t].u = 0.0;
            V[M].edge = h2;
            if (V[B].edge == t) V[B].edge = t2;
            (void)A;
        }
    }

    Diagram output() {
        Diagram d;
        std::vector<char> far(V.size(), 0);
        auto real_face = [&](int f) { return f >= 0 && F[f].edge >= 0 && S[F[f].site].kind != SK_FAR; };
        for (std::size_t h = 0; h < E.size(); ++h) {
            if (E[h].face < 0) continue;
            if (!real_face(E[h].face)) {
                far[E[h].origin] = 1;
                far[E[h ^ 1].origin] = 1;
            }
        }
        far[vinf] = 1;
        std::vector<std::int64_t> vmap(V.size(), -1);
        for (std::size_t v = 0; v < V.size(); ++v) {
            if (V[v].kind == VK_DEAD || V[v].kind == VK_INF || far[v]) continue;
            vmap[v] = std::int64_t(d.vclear.size());
            d.vxy.push_back(V[v].p.x);
            d.vxy.push_back(V[v].p.y);
            d.vclear.push_back(V[v].clr);
            d.vkind.push_back(V[v].kind == VK_END ? VERTEX_ENDPOINT
                                                  : (V[v].kind == VK_APEX ? VERTEX_APEX : VERTEX_REGULAR));
        }
        std::vector<std::int64_t> fmap(F.size(), -1);
        for (std::size_t f = 0; f < F.size(); ++f) {
            if (!real_face(int(f))) continue;
            fmap[f] = std::int64_t(d.f_kind.size());
            const Site& s = S[F[f].site];
            d.f_kind.push_back(s.okind);
            d.f_index.push_back(s.oindex);
            d.f_end.push_back(s.oend);
            d.f_edge.push_back(-1);
        }
        std::vector<std::int64_t> emap(E.size(), -1);
        std::int64_t ne = 0;
        for (std::size_t h = 0; h < E.size(); h += 2) {
            if (E[h].face < 0) continue;
            if (!real_face(E[h].face) || !real_face(E[h + 1].face)) continue;
            emap[h] = ne++;
            emap[h + 1] = ne++;
        }
        d.e_origin.resize(ne);
        d.e_next.resize(ne);
        d.e_prev.resize(ne);
        d.e_face.resize(ne);
        d.e_curve.resize(ne);
        d.e_u.resize(2 * ne);
        for (std::size_t h = 0; h < E.size(); ++h) {
            std::int64_t o = emap[h];
            if (o < 0) continue;
            int org = E[h].origin, dst = E[h ^ 1].origin;
            d.e_origin[o] = vmap[org];
            double u0 = E[h].u, u1 = E[h ^ 1].u;
            if (vmap[org] < 0) u0 = (u0 < u1) ? -INF : INF;
            if (vmap[dst] < 0) u1 = (u1 < u0) ? -INF : INF;
            d.e_u[2 * o] = u0;
            d.e_u[2 * o + 1] = u1;
            d.e_curve[o] = C[h >> 1];
            d.e_face[o] = fmap[E[h].face];
            // around infinity: skip the face's edges shared with the far sites
            int nx = E[h].next, guard = 0;
            while (emap[nx] < 0) {
                nx = E[nx].next;
                if (++guard > 100000000) internal("face chain does not close");
            }
            d.e_next[o] = emap[nx];
            if (d.f_edge[fmap[E[h].face]] < 0) d.f_edge[fmap[E[h].face]] = o;
        }
        for (std::int64_t o = 0; o < ne; ++o) d.e_prev[d.e_next[o]] = o;
        return d;
    }
};

// ---------------------------------------------------------------- input checks
struct SegRec {
    Vec2 l, r;  // lexicographic left and right
    int id;
};
bool lex_less(Vec2 a, Vec2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); }

[[noreturn]] void crossing(int a, int b) {
    int lo = std::min(a, b), hi = std::max(a, b);
    throw InputError("segment " + std::to_string(lo) + " crosses segment " + std::to_string(hi));
}

// do the closed segments a and b meet anywhere other than a shared end point?
bool bad_pair(const SegRec& a, const SegRec& b) {
    int o1 = orient2d(a.l, a.r, b.l), o2 = orient2d(a.l, a.r, b.r);
    int o3 = orient2d(b.l, b.r, a.l), o4 = orient2d(b.l, b.r, a.r);
    if (o1 == 0 && o2 == 0) {
        // collinear: overlap beyond a single shared point?
        auto key = [&](Vec2 p) { return std::make_pair(p.x, p.y); };
        auto amin = key(a.l), amax = key(a.r), bmin = key(b.l), bmax = key(b.r);
        auto lo = std::max(amin, bmin), hi = std::min(amax, bmax);
        return lo < hi;
    }
    if (o1 * o2 < 0 && o3 * o4 < 0) return true;
    auto on = [](Vec2 p, const SegRec& s) {  // p collinear with s: strictly inside?
        return lex_less(s.l, p) && lex_less(p, s.r);
    };
    if (o1 == 0 && on(b.l, a)) return true;
    if (o2 == 0 && on(b.r, a)) return true;
    if (o3 == 0 && on(a.l, b)) return true;
    if (o4 == 0 && on(a.r, b)) return true;
    return false;
}

// Is p within tol of the interior of s, farther than tol from both its ends?
// (Closer to an end it merges with that end instead.)
bool near_interior(Vec2 p, const SegRec& s, double tol) {
    Vec2 ab = s.r - s.l;
    double len = norm(ab);
    double t = dot(p - s.l, ab) / len;
    if (!(t > tol && t < len - tol)) return false;
    return std::fabs(cross(ab, p - s.l)) / len <= tol;
}

// Shamos-Hoey sweep: throws on the first pair of segments found that meet other
// than at a shared end point, or on an isolated point inside a segment. An end
// point or isolated point closer than tol to a segment's interior counts as on it:
// the diagram there would be finer than the precision points merge at.
void check_segments(const std::vector<SegRec>& segs, const std::vector<std::pair<Vec2, int>>& lone, double tol) {
    struct Ev {
        Vec2 p;
        int type;  // 0 remove, 1 point, 2 insert
        int id;
    };
    std::vector<Ev> ev;
    ev.reserve(2 * segs.size() + lone.size());
    for (std::size_t i = 0; i < segs.size(); ++i) {
        ev.push_back({segs[i].l, 2, int(i)});
        ev.push_back({segs[i].r, 0, int(i)});
    }
    for (auto& [p, id] : lone) ev.push_back({p, 1, id});
    std::sort(ev.begin(), ev.end(), [](const Ev& a, const Ev& b) {
        if (a.p.x != b.p.x) return a.p.x < b.p.x;
        if (a.p.y != b.p.y) return a.p.y < b.p.y;
        return a.type < b.type;
    });
    // a below b at the current sweep position (both in the status)
    auto below = [&](int ia, int ib) {
        if (ia == ib) return false;
        const SegRec& a = segs[ia];
        const SegRec& b = segs[ib];
        if (!lex_less(b.l, a.l)) {  // a started first (or same point)
            int o = orient2d(a.l, a.r, b.l);
            if (o == 0) o = orient2d(a.l, a.r, b.r);
            if (o == 0) return ia < ib;
            return o > 0;
        }
        int o = orient2d(b.l, b.r, a.l);
        if (o == 0) o = orient2d(b.l, b.r, a.r);
        if (o == 0) return ia < ib;
        return o < 0;
    };
    std::set<int, decltype(below)> status(below);
    std::vector<std::set<int, decltype(below)>::iterator> where(segs.size(), status.end());
    auto test = [&](int a, int b) {
        if (a == b) return;
        const SegRec& sa = segs[a];
        const SegRec& sb = segs[b];
        if (bad_pair(sa, sb)) crossing(sa.id, sb.id);
        for (int k = 0; k < 2; ++k) {
            const SegRec& x = k ? sa : sb;
            const SegRec& y = k ? sb : sa;
            if (near_interior(x.l, y, tol) || near_interior(x.r, y, tol))
                throw InputError("segment " + std::to_string(x.id) + " has an end point on segment " +
                                 std::to_string(y.id) + " (closer than 1e-12 of the extent to its interior)");
        }
    };
    for (const Ev& e : ev) {
        if (e.type == 2) {
            auto [it, ok] = status.insert(e.id);
            if (!ok) test(e.id, *it);
            where[e.id] = it;
            if (it != status.begin()) test(e.id, *std::prev(it));
            auto nx = std::next(it);
            if (nx != status.end()) test(e.id, *nx);
        } else if (e.type == 0) {
            auto it = where[e.id];
            if (it == status.end()) continue;
            auto nx = std::next(it);
            if (it != status.begin() && nx != status.end()) test(*std::prev(it), *nx);
            status.erase(it);
            where[e.id] = status.end();
        } else {
            // an isolated point: the segments right above and below it
            Vec2 p = e.p;
            auto it = std::partition_point(status.begin(), status.end(), [&](int ia) {
                return orient2d(segs[ia].l, segs[ia].r, p) > 0;  // p above a
            });
            if (it != status.begin()) --it;  // the segment just below, then the ones at and above
            for (int k = 0; k < 3; ++k) {
                if (it == status.end()) break;
                const SegRec& a = segs[*it];
                if ((orient2d(a.l, a.r, p) == 0 && lex_less(a.l, p) && lex_less(p, a.r)) || near_interior(p, a, tol))
                    throw InputError("point " + std::to_string(e.id) + " lies on segment " + std::to_string(a.id));
                ++it;
            }
        }
    }
}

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

Diagram build_local(const double* pts, std::size_t np, const double* segs, std::size_t ns, Progress* progress) {
    g_stats = std::getenv("INTAGLIO_VOR_STATS") != nullptr;
    g_validate = std::getenv("INTAGLIO_VOR_VALIDATE") != nullptr;
    g_stats_site = g_stats ? std::atoi(std::getenv("INTAGLIO_VOR_STATS")) : -1;
    auto T0 = std::chrono::steady_clock::now();
    auto lap = [&](const char* what) {
        if (!g_stats) return;
        auto t = std::chrono::steady_clock::now();
        fprintf(stderr, "%s %.4f\n", what, std::chrono::duration<double>(t - T0).count());
    };
    for (std::size_t i = 0; i < np; ++i)
        if (!std::isfinite(pts[2 * i]) || !std::isfinite(pts[2 * i + 1]))
            throw InputError("point " + std::to_string(i) + " is not finite");
    for (std::size_t i = 0; i < ns; ++i)
        for (int k = 0; k < 4; ++k)
            if (!std::isfinite(segs[4 * i + k])) throw InputError("segment " + std::to_string(i) + " is not finite");
    for (std::size_t i = 0; i < ns; ++i)
        if (segs[4 * i] == segs[4 * i + 2] && segs[4 * i + 1] == segs[4 * i + 3])
            throw InputError("segment " + std::to_string(i) + " has zero length");
    // distinct points: input points first, then segment end points
    struct PRec {
        Vec2 p;
        std::int64_t src;  // >= 0: input point; < 0: -(2*seg+end) - 1
    };
    std::vector<PRec> all;
    all.reserve(np + 2 * ns);
    for (std::size_t i = 0; i < np; ++i) all.push_back({Vec2(pts[2 * i], pts[2 * i + 1]), std::int64_t(i)});
    for (std::size_t i = 0; i < ns; ++i)
        for (int k = 0; k < 2; ++k)
            all.push_back({Vec2(segs[4 * i + 2 * k], segs[4 * i + 2 * k + 1]), -std::int64_t(2 * i + k) - 1});
    std::vector<std::size_t> order(all.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        if (all[a].p.x != all[b].p.x) return all[a].p.x < all[b].p.x;
        if (all[a].p.y != all[b].p.y) return all[a].p.y < all[b].p.y;
        return a < b;
    });
    Builder B;
    std::vector<int> site_of(all.size(), -1);
    // bounding box
    double xmin = INF, xmax = -INF, ymin = INF, ymax = -INF;
    for (auto& r : all) {
        xmin = std::min(xmin, r.p.x);
        xmax = std::max(xmax, r.p.x);
        ymin = std::min(ymin, r.p.y);
        ymax = std::max(ymax, r.p.y);
    }
    if (all.empty()) return Diagram{};
    Vec2 center((xmin + xmax) / 2, (ymin + ymax) / 2);
    double ext = std::max({xmax - xmin, ymax - ymin, 1e-300});
    double mag = std::max({std::fabs(xmin), std::fabs(xmax), std::fabs(ymin), std::fabs(ymax)});
    if (ext < 1e-12 * mag) ext = std::max(mag, 1.0);
    B.scale = ext;
    B.init(center, 1e4 * ext);
    std::vector<int> point_sites;
    std::vector<std::pair<Vec2, int>> lone;
    // points closer than 1e-12 of the extent to an earlier one merge into it
    const double merge_tol = 1e-12 * ext;
    std::vector<std::pair<Vec2, int>> recent;  // distinct points with x within merge_tol
    for (std::size_t i = 0; i < order.size(); ++i) {
        const PRec& r = all[order[i]];
        if (i > 0 && all[order[i - 1]].p == r.p) {
            site_of[order[i]] = site_of[order[i - 1]];
            continue;
        }
        while (!recent.empty() && recent.front().first.x < r.p.x - merge_tol) recent.erase(recent.begin());
        int near = -1;
        for (auto& [q, id] : recent)
            if (std::fabs(q.y - r.p.y) <= merge_tol && std::fabs(q.x - r.p.x) <= merge_tol) near = id;
        if (near >= 0) {
            site_of[order[i]] = near;
            continue;
        }
        Site s;
        s.kind = SK_POINT;
        s.a = r.p;
        if (r.src >= 0) {
            s.okind = SITE_POINT;
            s.oindex = r.src;
        } else {
            std::int64_t k = -r.src - 1;
            s.okind = SITE_ENDPOINT;
            s.oindex = k / 2;
            s.oend = k % 2;
        }
        B.S.push_back(s);
        int id = int(B.S.size()) - 1;
        site_of[order[i]] = id;
        point_sites.push_back(id);
        recent.push_back({r.p, id});
        if (recent.size() > 64) recent.erase(recent.begin());
        if (r.src >= 0) lone.push_back({r.p, int(r.src)});
    }
    // segments: validity
    std::vector<SegRec> recs(ns);
    for (std::size_t i = 0; i < ns; ++i) {
        Vec2 a(segs[4 * i], segs[4 * i + 1]), b(segs[4 * i + 2], segs[4 * i + 3]);
        recs[i] = lex_less(a, b) ? SegRec{a, b, int(i)} : SegRec{b, a, int(i)};
    }
    // an input point that is also a segment end point is not "lone"
    {
        std::vector<char> is_end(B.S.size(), 0);
        for (std::size_t i = 0; i < ns; ++i) {
            is_end[site_of[np + 2 * i]] = 1;
            is_end[site_of[np + 2 * i + 1]] = 1;
        }
        std::vector<std::pair<Vec2, int>> keep;
        for (auto& [p, id] : lone)
            if (!is_end[site_of[id]]) keep.push_back({p, id});
        lone.swap(keep);
    }
    lap("prep");
    if (ns > 0) check_segments(recs, lone, merge_tol);
    std::size_t total = point_sites.size() + ns;
    if (progress) progress->set_total(total);
    // point insertion in Hilbert order
    {
        std::vector<std::pair<std::uint64_t, int>> hk;
        hk.reserve(point_sites.size());
        for (int id : point_sites) {
            Vec2 p = B.S[id].a;
            double fx = (p.x - xmin) / ext, fy = (p.y - ymin) / ext;
            auto q = [](double f) {
                double g = std::clamp(f, 0.0, 1.0) * 65535.0;
                return std::uint32_t(g);
            };
            hk.push_back({hilbert(q(fx), q(fy), 16), id});
        }
        std::sort(hk.begin(), hk.end());
        B.last_site = 0;
        std::size_t cnt = 0;
        for (auto& [key, id] : hk) {
            B.insert_point(id);
            if (g_validate) B.validate("point", id);
            if (progress && (++cnt & 1023) == 0) {
                progress->advance(1024);
                progress->throw_if_cancelled();
            }
        }
    }
    lap("points");
    // segments in input order
    std::vector<int> seg_sites(ns);
    for (std::size_t i = 0; i < ns; ++i) {
        Site s;
        s.kind = SK_SEG;
        s.pa = site_of[np + 2 * i];
        s.pb = site_of[np + 2 * i + 1];
        if (s.pa == s.pb)
            throw InputError("segment " + std::to_string(i) + " has zero length (its ends are closer than 1e-12 of the extent)");
        s.a = B.S[s.pa].a;
        s.b = B.S[s.pb].a;
        Vec2 ab = s.b - s.a;
        s.len = norm(ab);
        s.d = ab / s.len;
        s.n = perp(s.d);
        s.pa = site_of[np + 2 * i];
        s.pb = site_of[np + 2 * i + 1];
        s.okind = SITE_SEGMENT;
        s.oindex = std::int64_t(i);
        B.S.push_back(s);
        seg_sites[i] = int(B.S.size()) - 1;
    }
    // segments in a fixed pseudo-random order (the expected work of a randomized
    // incremental construction; the input order would be adversarial for polygons)
    // BRIO: random rounds (each twice the previous), each round in Hilbert
    // order of the segment midpoints for memory locality
    std::vector<int> sorder(ns);
    std::iota(sorder.begin(), sorder.end(), 0);
    {
        std::uint64_t st = 0x9E3779B97F4A7C15ull;
        std::vector<int> round(ns);
        for (std::size_t i = 0; i < ns; ++i) {
            st ^= st << 13;
            st ^= st >> 7;
            st ^= st << 17;
            // round r with probability 2^-(R-r): geometric in the random bits
            int r = 0;
            std::uint64_t bits = st;
            while ((bits & 1) && r < 40) {
                ++r;
                bits >>= 1;
            }
            round[i] = r;
        }
        std::vector<std::uint64_t> key(ns);
        for (std::size_t i = 0; i < ns; ++i) {
            double mx = 0.5 * (segs[4 * i] + segs[4 * i + 2]), my = 0.5 * (segs[4 * i + 1] + segs[4 * i + 3]);
            auto q = [](double f) { return std::uint32_t(std::clamp(f, 0.0, 1.0) * 65535.0); };
            key[i] = hilbert(q((mx - xmin) / ext), q((my - ymin) / ext), 16);
        }
        std::sort(sorder.begin(), sorder.end(), [&](int a, int b) {
            if (round[a] != round[b]) return round[a] > round[b];
            if (key[a] != key[b]) return key[a] < key[b];
            return a < b;
        });
    }
    for (std::size_t i = 0; i < ns; ++i) {
        B.insert_segment(seg_sites[sorder[i]]);
        if (g_validate) B.validate("segment", seg_sites[sorder[i]]);
        if (progress && (i & 1023) == 1023) {
            progress->advance(1024);
            progress->throw_if_cancelled();
        }
    }
    if (g_stats) {
        fprintf(stderr, "pre %.3f grow %.3f rebuild %.3f\n", B.t_pre, B.t_grow, B.t_rebuild);
        fprintf(stderr, "walk %zu in %zu try %zu iter %zu cut %zu V %zu E %zu\n", B.stat_walk, B.stat_in, B.stat_try, B.stat_iter, B.stat_cut, B.V.size(), B.E.size());
    }
    lap("segments");
    if (g_validate) B.validate("all segments", -1);
    B.split_apexes();
    if (g_validate) B.validate("apexes", -1);
    Diagram out = B.output();
    lap("output");
    return out;
}

}  // namespace

// Builds in coordinates relative to a shift c near the drawing's centre, on a
// power-of-two grid as coarse as the drawing's extent: every difference x - c is
// then exact (so the exact predicates see the same geometry), and a drawing far
// from the origin keeps the conditioning of one at the origin.
Diagram build_voronoi(const double* pts, std::size_t np, const double* segs, std::size_t ns, Progress* progress) {
    double lo[2] = {INF, INF}, hi[2] = {-INF, -INF};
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
    if (!finite || np + ns == 0) return build_local(pts, np, segs, ns, progress);  // names the bad element
    double ext = std::max(hi[0] - lo[0], hi[1] - lo[1]);
    double mag = std::max({std::fabs(lo[0]), std::fabs(lo[1]), std::fabs(hi[0]), std::fabs(hi[1])});
    t_coord_eps = 16 * std::numeric_limits<double>::epsilon() * mag;
    double shift[2] = {0, 0};
    if (ext > 0) {
        double cell = std::ldexp(1.0, std::ilogb(ext));
        for (int k = 0; k < 2; ++k) shift[k] = std::round(0.5 * (lo[k] + hi[k]) / cell) * cell;
    }
    if (shift[0] == 0 && shift[1] == 0) return build_local(pts, np, segs, ns, progress);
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
    if (!exact) return build_local(pts, np, segs, ns, progress);
    Diagram d = build_local(P.data(), np, Sg.data(), ns, progress);
    for (std::size_t i = 0; i < d.vxy.size(); ++i) d.vxy[i] += shift[i & 1];
    for (Curve& c : d.e_curve) c.o = c.o + Vec2(shift[0], shift[1]);
    return d;
}

}  // namespace intaglio::voronoi
