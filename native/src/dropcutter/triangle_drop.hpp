// Drop-cutter against one triangle: the vertex, facet and edge tests of each
// cutter shape (flat, ball, bull, V, tapered ball).
//
// The cutter is a solid of revolution about a vertical axis: for 0 <= rho <= R
// its lowest surface point at distance rho from the axis is profile height
// h(rho) above the tip; above the profile's top edge (h(R)) it is a cylinder of
// radius R without end (flutes up to `length`, then shank, same radius). So a
// surface point q within distance R of the axis holds the tip at or above
// q.z - h(rho(q)), and the drop height is the largest such value over the
// triangle. `length` never changes a vertical drop (the cylinder can only touch
// along its bottom rim, which is the profile at rho = R).
//
// f(q) = q.z - h(|q - c|) is concave on the facet's plane and along each edge
// line (h is convex and non-decreasing in rho, rho convex), so its maximum over
// the triangle within the footprint is either the facet's stationary point
// (when inside the triangle), an edge's stationary point (when inside the
// edge), or a vertex. Each test locates its candidate, then re-evaluates it as
// a real point of the triangle within the footprint: every candidate is a
// height the cutter cannot go below, so rounding can only make a result
// (negligibly) low, never gouge.
//
// The tapered ball's profile is the tip ball (radius r) up to rho_t = r cos(a)
// and the tangent cone (slope 1/tan(a)) beyond, so h is C1 and convex: on a
// facet the contact is the ball point whose normal is the facet's when the
// facet is no steeper than the flank, else the rim (kShaft); on an edge line
// it is the ball's (sphere against a line), the cone's (the V's hyperbola
// slope match, with the apex below the tip) or the rim, whichever lies in its
// own band: f is concave, so the one stationary point in its band is the top.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "cutters/cutter.hpp"
#include "dropcutter/offset_ellipse.hpp"
#include "geometry/surface.hpp"

namespace intaglio::dropcutter {

// What part of the triangle (or of the cutter) made the contact.
enum ContactKind : std::int8_t {
    kNoContact = 0,  // nothing under the cutter above the floor
    kVertex = 1,     // a triangle corner
    kFacet = 2,      // the inside of a triangle
    kEdge = 3,       // the inside of a triangle edge
    kShaft = 4,      // the rim where the cutting profile meets the cylindrical
                     // body (V and tapered ball cutters on facets/edges steeper
                     // than the cone)
};

struct Contact {
    double z = -INFINITY;             // tip height
    Vec3 cc{NAN, NAN, NAN};           // cutter contact point on the surface
    std::int8_t kind = kNoContact;
    std::int32_t triangle = -1;       // index into Surface::triangles()
};

// The cutter constants the tests need, precomputed.
struct Profile {
    CutterKind kind;
    double R;      // radius
    double r;      // corner radius (Ball: R; Flat, V: 0)
    double a;      // R - r: flat-bottom / ring radius
    double k;      // V, tapered ball: the cone's rise per mm of radius, 1 / tan(half angle)
    double top;    // h(R)
    double rt = 0, ht = 0;  // tapered ball: where the cone meets the tip ball (radius, height)
    double ct = 0;          // tapered ball: cos(taper), |n_xy| of the flank's normal
    explicit Profile(const CutterShape& c)
        : kind(c.kind), R(c.radius), r(c.corner_radius), a(c.radius - c.corner_radius),
          k(c.kind == CutterKind::V || c.kind == CutterKind::TaperedBall ? 1.0 / std::tan(c.half_angle) : 0.0),
          top(c.profile_top()) {
        if (kind == CutterKind::Flat || kind == CutterKind::V) { r = 0; a = R; }
        if (kind == CutterKind::Ball) { r = R; a = 0; }
        if (kind == CutterKind::TaperedBall) {
            a = 0;
            rt = c.taper_start_radius();
            ht = c.taper_start_height();
            ct = std::cos(c.half_angle);
        }
    }
};

// min / max that compile to single instructions (std::fmin / fmax are
// library calls here because of their NaN rules; inputs are finite).
inline double dmin(double a, double b) { return b < a ? b : a; }
inline double dmax(double a, double b) { return a < b ? b : a; }

template <CutterKind K>
inline double profile_h(const Profile& P, double rho) {
    if constexpr (K == CutterKind::Flat) {
        (void)P; (void)rho;
        return 0.0;
    } else if constexpr (K == CutterKind::V) {
        return P.k * rho;
    } else if constexpr (K == CutterKind::TaperedBall) {
        if (rho > P.rt) return P.ht + P.k * (rho - P.rt);
        double q = P.r * P.r - rho * rho;
        return P.r - std::sqrt(q > 0 ? q : 0.0);
    } else {
        double u = rho - P.a;
        if (u <= 0) return 0.0;
        double q = P.r * P.r - u * u;
        return P.r - std::sqrt(q > 0 ? q : 0.0);
    }
}

// Is the XY projection of q inside (or on) the triangle's projection?
inline bool inside_xy(const Triangle& t, double qx, double qy) {
    double c0 = (t.p[1].x - t.p[0].x) * (qy - t.p[0].y) - (t.p[1].y - t.p[0].y) * (qx - t.p[0].x);
    double c1 = (t.p[2].x - t.p[1].x) * (qy - t.p[1].y) - (t.p[2].y - t.p[1].y) * (qx - t.p[1].x);
    double c2 = (t.p[0].x - t.p[2].x) * (qy - t.p[2].y) - (t.p[0].y - t.p[2].y) * (qx - t.p[2].x);
    return (c0 >= 0 && c1 >= 0 && c2 >= 0) || (c0 <= 0 && c1 <= 0 && c2 <= 0);
}

// The pruning bounds from tangents (concavity) are used only where the
// profile's slope is below kBoundSlopeLimit, and prune only when they are
// kBoundSlack below the best height: their rounding error (slope x size x
// epsilon) then stays far inside the slack.
constexpr double kBoundSlopeLimit = 1e4;
constexpr double kBoundSlack = 1e-9;

// Facets whose normal is this close to horizontal are walls: a vertical drop
// meets them on their edges and corners only. (Evaluating the plane of a
// steeper facet divides rounding by n.z; skipping it changes the result only
// for cutter locations within about height x n.z of the wall's foot.)
constexpr double kWallNormalZ = 1e-6;

// One drop query: a cutter location c, the best contact so far.
template <CutterKind K>
struct DropQuery {
    const Profile& P;
    Vec2 c;
    Contact best;

    DropQuery(const Profile& profile, Vec2 location, double floor) : P(profile), c(location) { best.z = floor; }

    double h(double rho) const { return profile_h<K>(P, rho); }

    // dh/drho of the toroidal profile (+inf at the rim)
    double bull_slope(double rho) const {
        double u = rho - P.a;
        if (u <= 0) return 0.0;
        double q = P.r * P.r - u * u;
        return q > 0 ? u / std::sqrt(q) : INFINITY;
    }

    void offer(double z, Vec3 cc, std::int8_t kind, std::int32_t tri) {
        if (z > best.z) {
            best.z = z;
            best.cc = cc;
            best.kind = kind;
            best.triangle = tri;
        }
    }

    // Distance in XY from c to a box; 0 inside.
    double xy_distance(const Box3& b) const {
        double dx = dmax(0.0, dmax(b.lo.x - c.x, c.x - b.hi.x));
        double dy = dmax(0.0, dmax(b.lo.y - c.y, c.y - b.hi.y));
        return std::sqrt(dx * dx + dy * dy);
    }

    // Upper bound of the tip height anything in the box can give (-inf: out of reach).
    double box_bound(const Box3& b) const {
        double dist = xy_distance(b);
        if (dist > P.R) return -INFINITY;
        return b.hi.z - h(dist);
    }

    // Can anything in the box raise the tip above best.z?
    bool may_raise(const Box3& b) const {
        if (b.hi.z <= best.z) return false;
        double dist = xy_distance(b);
        if (dist > P.R) return false;
        return b.hi.z - h(dist) > best.z;
    }

    void vertex_test(const Vec3& v, std::int32_t tri) {
        if (v.z <= best.z) return;
        double dx = v.x - c.x, dy = v.y - c.y;
        double rho2 = dx * dx + dy * dy;
        if (rho2 > P.R * P.R) return;
        offer(v.z - h(std::sqrt(rho2)), v, kVertex, tri);
    }

    // Tip height if the facet plane is touched at XY point q at distance rho
    // from c (q must be checked inside the triangle by the caller).
    static double plane_z(const Triangle& t, double qx, double qy) {
        const Vec3& n = t.normal;
        const Vec3& p = t.p[0];
        return p.z - (n.x * (qx - p.x) + n.y * (qy - p.y)) / n.z;
    }

    void facet_point(const Triangle& t, double qx, double qy, std::int8_t kind, std::int32_t tri) {
        if (!inside_xy(t, qx, qy)) return;
        double dx = qx - c.x, dy = qy - c.y;
        double rho = std::sqrt(dx * dx + dy * dy);
        if (rho > P.R) {
            if (rho > P.R * (1 + 1e-12)) return;
            rho = P.R;
        }
        double z = plane_z(t, qx, qy);
        offer(z - h(rho), Vec3{qx, qy, z}, kind, tri);
    }

    void facet_test(const Triangle& t, std::int32_t tri) {
        const Vec3& n = t.normal;
        if (n.z < kWallNormalZ) return;
        const double nxy = std::sqrt(n.x * n.x + n.y * n.y);
        // uphill unit direction in XY
        const double gx = nxy > 0 ? -n.x / nxy : 0.0, gy = nxy > 0 ? -n.y / nxy : 0.0;
        if constexpr (K == CutterKind::Flat) {
            // f = plane on the disk: highest at the uphill rim
            facet_point(t, c.x + P.R * gx, c.y + P.R * gy, kFacet, tri);
        } else if constexpr (K == CutterKind::V) {
            // gentler than the cone: the tip; steeper: the rim
            facet_point(t, c.x, c.y, kFacet, tri);
            if (nxy > 0) facet_point(t, c.x + P.R * gx, c.y + P.R * gy, kShaft, tri);
        } else if constexpr (K == CutterKind::TaperedBall) {
            // no steeper than the flank: the ball point with the facet's normal
            // (rho = r sin(slope)); steeper: the rim. At equal slopes the whole
            // flank line touches and both give the same height.
            if (nxy <= P.ct) {
                double t_rho = P.r * nxy;
                facet_point(t, c.x + t_rho * gx, c.y + t_rho * gy, kFacet, tri);
            } else {
                facet_point(t, c.x + P.R * gx, c.y + P.R * gy, kShaft, tri);
            }
        } else {
            // the torus / sphere normal matches the facet normal at
            // rho = a + r sin(theta), sin(theta) = |n_xy|
            double t_rho = P.a + P.r * nxy;
            facet_point(t, c.x + t_rho * gx, c.y + t_rho * gy, kFacet, tri);
        }
    }

    void edge_test(const Vec3& p1, const Vec3& p2, std::int32_t tri) {
        const double ex = p2.x - p1.x, ey = p2.y - p1.y;
        const double L2 = ex * ex + ey * ey;
        if (!(L2 > 0)) return;  // vertical edge: its corners decide
        const double L = std::sqrt(L2);
        const double ux = ex / L, uy = ey / L;
        const double wx = p1.x - c.x, wy = p1.y - c.y;
        const double x1 = wx * ux + wy * uy;  // p1 along the edge, c's foot at 0
        const double d = std::fabs(ux * wy - uy * wx);
        if (d > P.R) return;
        const double dz = p2.z - p1.z;
        const double xu = std::sqrt(dmax(0.0, P.R * P.R - d * d));  // half chord of the footprint
        {
            // the part of the edge over the footprint, and its highest point:
            // no point of it can hold the tip above that height less h(d)
            const double s_lo = dmax(0.0, (-xu - x1) / L), s_hi = dmin(1.0, (xu - x1) / L);
            if (s_lo > s_hi) return;
            const double z_top = p1.z + (dz > 0 ? s_hi : s_lo) * dz;
            if (z_top - h(d) <= best.z) return;
        }
        const double m = dz / L;
        double x;  // contact along the line, c's foot at 0
        std::int8_t kind = kEdge;
        if (dz == 0) {
            x = 0;  // level edge: nearest to the axis is lowest on the profile
        } else if constexpr (K == CutterKind::Flat) {
            x = m > 0 ? xu : -xu;
        } else if constexpr (K == CutterKind::Ball) {
            // sphere of radius R against a line = cylinder of radius R around it
            x = m * xu / std::sqrt(1 + m * m);
        } else if constexpr (K == CutterKind::V) {
            // cone sliced by the vertical plane of the line: a hyperbola; slopes
            // match at x = sign(m) |m| d / sqrt(k^2 - m^2), else the rim
            double am = std::fabs(m);
            double xs = am < P.k ? am * d / std::sqrt(P.k * P.k - m * m) : INFINITY;
            if (xs < xu) {
                x = m > 0 ? xs : -xs;
            } else {
                x = m > 0 ? xu : -xu;
                kind = kShaft;
            }
        } else if constexpr (K == CutterKind::TaperedBall) {
            x = tapered_edge_x(d, m, xu, kind);
        } else {  // Bull
            // Cheap exact filter before the root find: f is concave along the
            // line, so from its values and slopes at the ends of the part over
            // the footprint we know whether the maximum is inside, and the two
            // tangent lines bound it from above.
            const double xa = dmax(x1, -xu), xb = dmin(x1 + L, xu);
            const double za = p1.z + (xa - x1) * m, zb = p1.z + (xb - x1) * m;
            const double ra = std::sqrt(xa * xa + d * d), rb = std::sqrt(xb * xb + d * d);
            const double fa = za - h(ra), fb = zb - h(rb);
            const double ga = m - bull_slope(ra) * (ra > 0 ? xa / ra : 0.0);
            const double gb = m - bull_slope(rb) * (rb > 0 ? xb / rb : 0.0);
            if (ga <= 0 || gb >= 0) return;  // highest at an end: a corner (or no contact)
            // Tangents meet at xa + t; written so nothing cancels. Only with
            // moderate slopes: near the rim h' is huge and rounding in the
            // bound would outgrow the slack.
            if (ga < kBoundSlopeLimit && -gb < kBoundSlopeLimit) {
                const double bound = fa + ga * ((fb - fa) - gb * (xb - xa)) / (ga - gb);
                if (bound + kBoundSlack <= best.z) return;
            }
            if (std::fabs(m) < 1e-10) {
                // level to rounding: any point over the flat bottom is as good;
                // take its uphill end (the limit of the general case)
                double xf = std::sqrt(dmax(0.0, P.a * P.a - d * d));
                x = m > 0 ? xf : -xf;
            } else {
                x = torus_line_contact_x(d, m, P.a, P.r);
            }
        }
        // the contact as a real point of the edge
        const double s = (x - x1) / L;
        if (!(s >= 0 && s <= 1)) return;
        const Vec3 q{p1.x + s * ex, p1.y + s * ey, p1.z + s * dz};
        const double qx = q.x - c.x, qy = q.y - c.y;
        double rho = std::sqrt(qx * qx + qy * qy);
        if (rho > P.R) {
            if (rho > P.R * (1 + 1e-12)) return;
            rho = P.R;
        }
        offer(q.z - h(rho), q, kind, tri);
    }

    // Tapered ball against the line y = d, z = m x (canonical frame, m != 0):
    // the x of the top of f(x) = m x - h(sqrt(x^2 + d^2)) on [-xu, xu].
    // The ball part's stationary point is the sphere's (tip ball against the
    // line); the cone part's is the V's (its apex lies below the tip, which
    // shifts h but not h'); f is concave, so the first that lies in its own
    // band is the top, else the rim (the flank is gentler than the line).
    double tapered_edge_x(double d, double m, double xu, std::int8_t& kind) const {
        const double sgn = m > 0 ? 1.0 : -1.0;
        if (d < P.r) {
            const double xb = m * std::sqrt(P.r * P.r - d * d) / std::sqrt(1 + m * m);
            if (xb * xb + d * d <= P.rt * P.rt) return xb;
        }
        const double am = std::fabs(m);
        if (am < P.k) {
            const double xs = am * d / std::sqrt(P.k * P.k - m * m);
            if (xs < xu) return sgn * xs;
        }
        kind = kShaft;
        return sgn * xu;
    }

    // The cheap tests (corners, facet) and the edges, which may need a root find.
    void corners_and_facet(const Triangle& t, std::int32_t tri) {
        vertex_test(t.p[0], tri);
        vertex_test(t.p[1], tri);
        vertex_test(t.p[2], tri);
        facet_test(t, tri);
    }
    void edges(const Triangle& t, std::int32_t tri) {
        edge_test(t.p[0], t.p[1], tri);
        edge_test(t.p[1], t.p[2], tri);
        edge_test(t.p[2], t.p[0], tri);
    }
    void triangle(const Triangle& t, std::int32_t tri) {
        corners_and_facet(t, tri);
        edges(t, tri);
    }

    // The triangle, unless its box shows it cannot raise best.z.
    // dh/drho for any shape (+inf at the rim of Ball and Bull)
    double slope(double rho) const {
        if constexpr (K == CutterKind::Flat) {
            (void)rho;
            return 0.0;
        } else if constexpr (K == CutterKind::V) {
            (void)rho;
            return P.k;
        } else if constexpr (K == CutterKind::TaperedBall) {
            if (rho >= P.rt) return P.k;
            return rho / std::sqrt(P.r * P.r - rho * rho);
        } else {
            return bull_slope(rho);
        }
    }

    // The triangle, unless a bound shows it cannot raise best.z: first its
    // box, then tangent planes. f is concave on the triangle within the
    // footprint, so from a corner v inside the footprint, f(q) <= f(v) +
    // f'(v; q - v) for every such q; that linear bound is largest at a
    // corner, and the least of these bounds over the inside corners is
    // within second order of the triangle's true maximum. The corner tests
    // come free with it.
    void triangle_pruned(const Triangle& t, std::int32_t tri) {
        if (!may_raise(t.bounds())) return;
        double fv[3], gx[3], gy[3];
        bool base[3];
        const double R2 = P.R * P.R;
        for (int i = 0; i < 3; ++i) {
            const Vec3& v = t.p[i];
            const double dx = v.x - c.x, dy = v.y - c.y;
            const double rho2 = dx * dx + dy * dy;
            base[i] = false;
            if (rho2 > R2) continue;
            const double rho = std::sqrt(rho2);
            fv[i] = v.z - h(rho);
            offer(fv[i], v, kVertex, tri);
            // gradient of h(rho(q)) at v; at the axis the profile has no
            // slope except for V, where dropping the term only loosens the bound
            const double sl = rho > 0 ? slope(rho) : 0.0;
            if (!(sl < kBoundSlopeLimit)) continue;  // near the rim: rounding would spoil the bound
            gx[i] = rho > 0 ? sl * dx / rho : 0.0;
            gy[i] = rho > 0 ? sl * dy / rho : 0.0;
            base[i] = true;
        }
        double ub = INFINITY;
        for (int i = 0; i < 3; ++i) {
            if (!base[i]) continue;
            const Vec3& v = t.p[i];
            double m = fv[i];
            for (int j = 0; j < 3; ++j) {
                if (j == i) continue;
                const Vec3& w = t.p[j];
                const double lin = fv[i] + (w.z - v.z) - gx[i] * (w.x - v.x) - gy[i] * (w.y - v.y);
                m = dmax(m, lin);
            }
            ub = dmin(ub, m);
        }
        if (ub + kBoundSlack <= best.z) return;
        facet_test(t, tri);
        edges(t, tri);
    }
};

}  // namespace intaglio::dropcutter
