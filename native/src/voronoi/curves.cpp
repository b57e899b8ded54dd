// Curves and predicates of the construction: the bisector of two sites, where
// a new site is closer than an edge's sites along it, and where on a cut edge
// the new vertex goes.
#include <algorithm>
#include <cmath>

#include "voronoi/builder.hpp"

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

namespace build {

[[noreturn]] void internal(const std::string& what) {
    throw std::runtime_error("voronoi: internal topology error: " + what);
}

// Turn of a -> b around p, with directions closer than kCollinearRad to opposite
// counted as collinear: the end point's face between two such segments is a
// sliver the conflict tests (tolerances near 1e-9) cannot resolve, so the
// decisions at shared end points treat it as the exact continuation (the face
// vanishes; the bisector is the perpendicular through p, off by at most half the
// angle). Used the same way at every insertion, so the structure at an end point
// stays consistent. coord_eps is the input's own position uncertainty (a few
// ulps of its largest coordinate, before the build's shift): a cross product
// within what moving the ends by that much can change is collinear too.
int orient_tol(Vec2 p, Vec2 a, Vec2 b, double coord_eps) {
    Vec2 u = a - p, v = b - p;
    double cr = u.x * v.y - u.y * v.x;
    double lu = std::sqrt(u.x * u.x + u.y * u.y), lv = std::sqrt(v.x * v.x + v.y * v.y);
    double lim = kCollinearRad * lu * lv + coord_eps * (lu + lv);
    if (std::fabs(cr) <= lim && u.x * v.x + u.y * v.y < 0) return 0;
    return orient2d(p, a, b);
}

// distance to a site; an open segment only sees points over its interior
double site_distance(const Site& s, Vec2 x) {
    if (s.kind != SK_SEGMENT) return length(x - s.a);
    Vec2 w = x - s.a;
    double t = dot(w, s.d);
    if (!(t > 0 && t < s.len)) return INF;
    return std::fabs(dot(w, s.n));
}

namespace {
// the perpendicular bisector of points a and b
Curve point_bisector(Vec2 a, Vec2 b) {
    Curve c;
    Vec2 ab = b - a;
    double l = norm(ab);
    c.kind = CURVE_LINE;
    c.o = (a + b) * 0.5;
    c.d = perp(ab) / l;
    c.a = 0.5 * l;
    return c;
}
}  // namespace

// the bisector of point site pi and segment g (hint: a point on the wanted piece)
Curve Builder::point_segment_curve(int pi, const Site& g, Vec2 hint) const {
    const Site& p = sites[pi];
    Curve c;
    double delta = dot(p.a - g.a, g.n);
    if (!is_endpoint_of(pi, g) && std::fabs(delta) <= 1e-14 * scale) {
        // a point on the segment's line beyond it: next to the segment's
        // slab the segment is as far as its nearer end point
        Vec2 e = norm2(p.a - g.a) < norm2(p.a - g.b) ? g.a : g.b;
        return point_bisector(p.a, e);
    }
    if (is_endpoint_of(pi, g) || delta == 0) {
        // the separator: the perpendicular through the end point
        c.kind = CURVE_LINEAR;
        c.o = p.a;
        double side = dot(hint - p.a, g.n);
        c.d = side >= 0 ? g.n : -g.n;
        c.c0 = 0;
        c.c1 = 1;
        return c;
    }
    Vec2 nn = delta > 0 ? g.n : -g.n;  // = curve_normal(c): g.n is perp(g.d)
    c.kind = CURVE_PARABOLA;
    c.side = delta > 0 ? 1 : -1;
    delta = std::fabs(delta);
    c.o = p.a - nn * delta;
    c.d = g.d;
    c.a = delta;
    return c;
}

// the bisector of two segments (hint: a point on the wanted piece)
Curve Builder::segment_segment_curve(const Site& t, const Site& s, Vec2 hint) const {
    Curve c;
    c.kind = CURVE_LINEAR;
    int shared = -1;
    if (t.pa == s.pa || t.pa == s.pb) shared = t.pa;
    if (t.pb == s.pa || t.pb == s.pb) shared = t.pb;
    double s1 = dot(hint - t.a, t.n) >= 0 ? 1.0 : -1.0;
    double s2 = dot(hint - s.a, s.n) >= 0 ? 1.0 : -1.0;
    Vec2 m1 = t.n * s1, m2 = s.n * s2;
    if (shared >= 0) {
        Vec2 p = sites[shared].a;
        Vec2 ot = t.pa == shared ? t.b : t.a;
        Vec2 os = s.pa == shared ? s.b : s.a;
        if (turn(p, ot, os) == 0) {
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
        Vec2 p = sites[shared].a;
        Vec2 dir = ls >= ln ? sum / ls : perp(nu) / ln;
        if (dot(hint - p, dir) < 0) dir = -dir;
        c.o = p;
        c.d = dir;
        c.c0 = 0;
        c.c1 = dot(dir, m1);
        return c;
    }
    if (ln < 1e-300) {
        // parallel: constant clearance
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

// the bisector curve of sites ti and si; hint: a point on the wanted piece
Curve Builder::make_curve(int ti, int si, Vec2 hint) const {
    const Site& t = sites[ti];
    const Site& s = sites[si];
    if (t.kind != SK_SEGMENT && s.kind != SK_SEGMENT) return point_bisector(t.a, s.a);
    if (t.kind != SK_SEGMENT) return point_segment_curve(ti, s, hint);
    if (s.kind != SK_SEGMENT) return point_segment_curve(si, t, hint);
    return segment_segment_curve(t, s, hint);
}

// sign of (distance to site s)^2 - clearance^2 at parameter u of curve c
double conflict_sign(const Curve& c, const Site& s, double u, double slab_tol) {
    Vec2 x = curve_point(c, u);
    double d2;
    if (s.kind != SK_SEGMENT) {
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

namespace {
void quad_roots(double qa, double qb, double qc, double lo, double hi, std::vector<double>& out) {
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
}  // namespace

// Parameters in (lo, hi) where the conflict with site s can change along
// curve c: the roots of (distance to s)^2 = clearance^2 (quadratic in u for
// every curve kind) and, for a segment, the crossings of its slab boundaries.
void conflict_breaks(const Curve& c, const Site& s, double lo, double hi, std::vector<double>& out) {
    const double A = c.a;
    if (s.kind != SK_SEGMENT) {
        Vec2 w = c.o - s.a;
        double wd = dot(w, c.d), ww = dot(w, w);
        if (c.kind == CURVE_LINE) {
            quad_roots(0, 2 * wd, ww - A * A, lo, hi, out);
        } else if (c.kind == CURVE_PARABOLA) {
            double wn = dot(w, curve_normal(c));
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
        Vec2 cn = curve_normal(c);
        double ga = dot(cn, s.n), t2 = dot(cn, s.d);
        for (double sg : {-1.0, 1.0}) quad_roots(ga + sg, 2 * A * be, 2 * A * al + (ga + sg) * A * A, lo, hi, out);
        for (double T : {0.0, s.len}) quad_roots(t2, 2 * A * t1, 2 * A * (t0 - T) + t2 * A * A, lo, hi, out);
    } else {
        for (double sg : {-1.0, 1.0}) quad_roots(0, be - sg * c.c1, al - sg * c.c0, lo, hi, out);
        for (double T : {0.0, s.len}) quad_roots(0, t1, t0 - T, lo, hi, out);
    }
}
namespace {

// The function whose sign change on a cut edge is the new vertex: negative
// while the new site is closer than the edge's sites. On an edge of one of the
// new segment's end point faces the segment wins exactly inside its slab, so
// there it is the signed distance past the end point's perpendicular (well
// conditioned, unlike the tangency).
struct CutFunction {
    const Curve& c;
    const Site& s;
    int slab_end;  // -1, or which end point's face the edge bounds (0: a, 1: b)
    double operator()(double u) const {
        if (slab_end >= 0) {
            double t = dot(curve_point(c, u) - s.a, s.d);
            return slab_end == 0 ? -t : t - s.len;
        }
        return conflict_sign(c, s, u);
    }
};

// A bracket of a sign change of f: f(lo) < 0 <= f(hi) (lo > hi allowed).
struct Bracket {
    double lo, flo, hi, fhi;
};

// Below this width a bracket's middle is the vertex to within rounding: the
// curve's base point is of the drawing's size, so a finer parameter would not
// move the vertex's coordinates (on a parabola they move |u| / a times as far
// as the parameter).
double settled_width(const Curve& c, double lo, double hi, double scale) {
    double w = 2.3e-16 * (std::fabs(lo) + std::fabs(hi)) + 1e-16 * scale;
    if (c.kind == CURVE_PARABOLA) w /= 1 + std::max(std::fabs(lo), std::fabs(hi)) / c.a;
    return w;
}

// The break r is the crossing to within its rounding: a bracket of r and a
// point just past it on the side f(r) says, when the sign change holds there
// (inside the bracket [lo, hi] found, in the direction dir from lo to hi).
bool tight_bracket(const CutFunction& f, double r, double dir, double scale, Bracket& b) {
    const double lo = b.lo, hi = b.hi;
    const double fr = f(r);
    for (double rel : {1e-14, 1e-9}) {
        double dl = rel * (std::fabs(r) + scale) * dir;
        double q = fr < 0 ? r + dl : r - dl;
        if (!((q - lo) * (hi - q) > 0)) continue;
        double fq = f(q);
        if (fr < 0 && !(fq < 0)) {
            b = {r, fr, q, fq};
            return true;
        }
        if (!(fr < 0) && fq < 0) {
            b = {q, fq, r, fr};
            return true;
        }
    }
    return false;
}

// Brackets the first sign change of f on [a, b] (a in conflict) between the
// breaks of the conflict along c: f can change sign several times on one edge (a
// parabola leaving and re-entering the segment's slab, a vertex that is exactly
// undecided at the far end), and a plain bracketed solve may converge to a later
// change, which puts the new vertex on the wrong side. Values of f the bracket
// has not evaluated are NaN.
Bracket bracket_first_change(const CutFunction& f, double a, double b, double scale, std::vector<double>& breaks) {
    breaks.clear();
    conflict_breaks(f.c, f.s, std::min(a, b), std::max(a, b), breaks);
    std::sort(breaks.begin(), breaks.end());
    if (b < a) std::reverse(breaks.begin(), breaks.end());
    breaks.push_back(b);
    double prev = a, prev_mid = a, f_prev_mid = NAN;
    for (double r : breaks) {
        double m = 0.5 * (prev + r);
        if (m == prev || m == r) {  // no room between the breaks: nothing to test
            prev_mid = m;
            f_prev_mid = NAN;
            prev = r;
            continue;
        }
        double fm = f(m);
        if (!(fm < 0)) {
            Bracket br{prev_mid, f_prev_mid, m, fm};
            if (prev != a) tight_bracket(f, prev, r > prev ? 1.0 : -1.0, scale, br);
            return br;
        }
        prev_mid = m;
        f_prev_mid = fm;
        prev = r;
    }
    return {prev_mid, f_prev_mid, b, NAN};  // in conflict all along: the far end
}

// Illinois regula falsi on the smooth part of f, bisection when it stalls or
// meets the jump at a segment's slab boundary; f(lo) < 0 <= f(hi) expected.
double refine_change(const CutFunction& f, Bracket br, double scale, std::size_t& steps) {
    double lo = br.lo, hi = br.hi;
    double flo = std::isnan(br.flo) ? f(lo) : br.flo, fhi = std::isnan(br.fhi) ? f(hi) : br.fhi;
    if (!(flo < 0)) flo = -1e-300;
    if (!(fhi >= 0)) fhi = 0;
    int side = 0;
    for (int it = 0; it < 200; ++it) {
        double w = std::fabs(hi - lo);
        if (w <= settled_width(f.c, lo, hi, scale)) break;
        ++steps;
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

}  // namespace

// The parameter on the cut edge h (origin in the conflict region) where the
// conflict with s ends: the new vertex.
double Builder::solve_on_edge(int h, const Site& s) {
    const Curve& c = edges.curve(h);
    double lo = edges[h].u, hi = edges[h ^ 1].u;
    int slab_end = -1;
    if (s.kind == SK_SEGMENT) {
        // (by face number: the end points' faces are at hand, the edge's sites are not)
        int fl = edges[h].face, fr = edges[h ^ 1].face, fa = sites[s.pa].face, fb = sites[s.pb].face;
        if (fl == fa || fr == fa) slab_end = 0;
        else if (fl == fb || fr == fb) slab_end = 1;
    }
    const CutFunction f{c, s, slab_end};
    if (!std::isfinite(hi)) {
        // an edge to infinity: step out until the conflict ends
        double sg = hi > 0 ? 1.0 : -1.0;
        double step = std::max(scale, std::fabs(lo));
        double x = lo + sg * step;
        for (int i = 0; i < 200 && f(x) < 0; ++i) {
            step *= 2;
            x = lo + sg * step;
        }
        hi = x;
    }
    if (s.kind != SK_SEGMENT && c.kind == CURVE_LINE) {
        // point-point bisector and a new point: closed form
        Vec2 w = c.o - s.a;
        double den = 2 * dot(c.d, w);
        double u = (c.a * c.a - dot(w, w)) / den;
        if (std::isfinite(u) && u >= std::min(lo, hi) && u <= std::max(lo, hi)) return u;
    }
    return refine_change(f, bracket_first_change(f, lo, hi, scale, breaks), scale, stats.solver_steps);
}

}  // namespace build
}  // namespace intaglio::voronoi
