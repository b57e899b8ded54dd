#include "waterline/push_cutter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace intaglio::waterline {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Intervals shorter than this (mm) are tangencies, not cuts.
constexpr double kMinInterval = 1e-7;

// A point of the triangle the cutter reaches with less than this much to
// spare sideways (mm) is grazed, not cut into (rounding makes exact grazes
// come out up to ~1e-7 wide; a V tip 2e-7 mm into a level face is touching).
constexpr double kGraze = 2e-7;

struct Reach {
    double lo = kInf, hi = -kInf;
    bool deep = false;  // some candidate cuts in (not only grazing touches)
    void add(double x) {
        if (!std::isfinite(x)) return;
        lo = std::fmin(lo, x);
        hi = std::fmax(hi, x);
    }
};

enum class Band { Cylinder, Sphere, Cone, Torus };

struct Edge {
    Vec3 a, d;  // q(t) = a + d t, t in [0, 1]
    double y0, z0;
    Vec3 at(double t) const { return a + d * t; }
};

// The sphere band's radius (Ball: R; tapered ball: its tip ball) and the
// height of the cone band's apex above the tip (V: 0; tapered ball: below the
// tip, where the flank's line meets the axis).
double sphere_radius(const CutterShape& c) {
    return c.kind == CutterKind::TaperedBall ? c.corner_radius : c.radius;
}
double cone_apex(const CutterShape& c) {
    if (c.kind != CutterKind::TaperedBall) return 0.0;
    return c.taper_start_height() - c.taper_start_radius() / std::tan(c.half_angle);
}

// Radius of the band's section at height dz (dz inside the band).
double band_radius(const CutterShape& c, Band band, double dz) {
    switch (band) {
        case Band::Cylinder: return c.radius;
        case Band::Sphere: return std::sqrt(std::fmax(0.0, dz * (2 * sphere_radius(c) - dz)));
        case Band::Cone: return std::fmax(0.0, dz - cone_apex(c)) * std::tan(c.half_angle);
        case Band::Torus:
            return (c.radius - c.corner_radius) +
                   std::sqrt(std::fmax(0.0, dz * (2 * c.corner_radius - dz)));
    }
    return c.radius;
}

// Adds both positions where the cutter touches q(t) (t inside the reach domain).
void touch_point(const CutterShape& c, Band band, const Edge& e, double t, Reach& r) {
    Vec3 q = e.at(t);
    double rho = band_radius(c, band, q.z - e.z0);
    double ey = q.y - e.y0;
    double w = std::sqrt(std::fmax(0.0, rho * rho - ey * ey));
    r.add(q.x - w);
    r.add(q.x + w);
    if (w > kGraze) r.deep = true;
}

// Clip [ta, tb] by a + b t >= 0. An edge parallel to the fiber that the cutter
// only grazes (a == 0 along the whole edge) touches without cutting in: empty.
void clip_linear(double a, double b, double& ta, double& tb) {
    if (b == 0) {
        if (a <= 0) tb = ta - 1;  // empty
        return;
    }
    double t0 = -a / b;
    if (b > 0) ta = std::fmax(ta, t0);
    else tb = std::fmin(tb, t0);
}

// Real roots of a t^2 + b t + c = 0 (a, b may vanish); n = count.
int solve_quadratic(double a, double b, double c, double roots[2]) {
    double scale = std::fmax(std::fabs(a), std::fmax(std::fabs(b), std::fabs(c)));
    if (scale == 0 || !std::isfinite(scale)) return 0;
    a /= scale;
    b /= scale;
    c /= scale;
    if (std::fabs(a) < 1e-13) {
        if (std::fabs(b) < 1e-13) return 0;
        roots[0] = -c / b;
        return 1;
    }
    double disc = b * b - 4 * a * c;
    if (disc < 0) {
        if (disc < -1e-12 * std::fmax(b * b, std::fabs(4 * a * c))) return 0;
        disc = 0;
    }
    double s = std::sqrt(disc);
    double q = -0.5 * (b + (b >= 0 ? s : -s));
    if (q == 0) {  // b = 0 and c = 0: a double root at 0
        roots[0] = roots[1] = 0;
        return 2;
    }
    roots[0] = q / a;
    roots[1] = c / q;
    return 2;
}

// Maximum of a concave function on [a, b] by golden-section search.
template <class F>
double golden_max(F&& f, double a, double b, int iterations = 56) {
    const double g = 0.6180339887498949;
    double x1 = b - g * (b - a), x2 = a + g * (b - a);
    double f1 = f(x1), f2 = f(x2);
    for (int i = 0; i < iterations && b - a > 1e-15; ++i) {
        if (f1 < f2) {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + g * (b - a);
            f2 = f(x2);
        } else {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - g * (b - a);
            f1 = f(x1);
        }
    }
    return 0.5 * (a + b);
}

// Root of k between lo (k < 0) and hi (k >= 0); returns a point where k >= 0.
template <class F>
double bisect_to_valid(F&& k, double lo, double hi) {
    for (int i = 0; i < 64 && std::fabs(hi - lo) > 1e-15; ++i) {
        double m = 0.5 * (lo + hi);
        if (k(m) >= 0) hi = m;
        else lo = m;
    }
    return hi;
}

void push_edge_band(const CutterShape& c, const Edge& e, Band band, double dz_lo, double dz_hi, Reach& r) {
    const Vec3& d = e.d;
    const double d0 = e.a.z - e.z0;  // dz(t) = d0 + d.z t
    const double e0 = e.a.y - e.y0;  // ey(t) = e0 + d.y t
    double ta = 0, tb = 1;
    if (d.z == 0) {
        // Level edge: inside the band or not; resting exactly at the tip height is no cut.
        if (!(d0 >= dz_lo && d0 <= dz_hi) || d0 <= 0) return;
    } else {
        double t1 = (dz_lo - d0) / d.z;
        double t2 = std::isfinite(dz_hi) ? (dz_hi - d0) / d.z : (d.z > 0 ? kInf : -kInf);
        ta = std::fmax(0.0, std::fmin(t1, t2));
        tb = std::fmin(1.0, std::fmax(t1, t2));
        if (!(ta <= tb)) return;
    }
    if (band == Band::Torus) {
        auto reach = [&](double t) {  // concave: > 0 where the torus band reaches q(t) from the fiber
            Vec3 q = e.at(t);
            return band_radius(c, band, std::fmin(c.corner_radius, std::fmax(0.0, q.z - e.z0))) -
                   std::fabs(q.y - e.y0);
        };
        double ka = reach(ta), kb = reach(tb);
        double da = ta, db = tb;
        if (ka < 0 || kb < 0) {
            double tm = golden_max(reach, ta, tb);
            if (reach(tm) < 0) return;
            if (ka < 0) da = bisect_to_valid(reach, ta, tm);
            if (kb < 0) db = bisect_to_valid(reach, tb, tm);
        }
        touch_point(c, band, e, da, r);
        touch_point(c, band, e, db, r);
        auto xpos = [&](double t, double sign) {
            Vec3 q = e.at(t);
            double rho = band_radius(c, band, std::fmin(c.corner_radius, std::fmax(0.0, q.z - e.z0)));
            double ey = q.y - e.y0;
            return q.x + sign * std::sqrt(std::fmax(0.0, rho * rho - ey * ey));
        };
        if (db > da) {
            touch_point(c, band, e, golden_max([&](double t) { return xpos(t, 1.0); }, da, db), r);
            touch_point(c, band, e, golden_max([&](double t) { return -xpos(t, -1.0); }, da, db), r);
        }
        return;
    }
    // Reach domain and h(t) = rho(dz)^2 - ey^2 = h2 t^2 + h1 t + h0.
    double h2, h1, h0;
    if (band == Band::Cylinder) {
        const double R = c.radius;
        clip_linear(R - e0, -d.y, ta, tb);
        clip_linear(R + e0, d.y, ta, tb);
        h2 = -d.y * d.y;
        h1 = -2 * e0 * d.y;
        h0 = R * R - e0 * e0;
    } else if (band == Band::Cone) {
        // heights from the cone's apex
        const double k = std::tan(c.half_angle), a0 = d0 - cone_apex(c);
        clip_linear(k * a0 - e0, k * d.z - d.y, ta, tb);
        clip_linear(k * a0 + e0, k * d.z + d.y, ta, tb);
        h2 = k * k * d.z * d.z - d.y * d.y;
        h1 = 2 * k * k * a0 * d.z - 2 * e0 * d.y;
        h0 = k * k * a0 * a0 - e0 * e0;
    } else {  // Sphere
        const double R = sphere_radius(c);
        h2 = -(d.z * d.z + d.y * d.y);
        h1 = 2 * R * d.z - 2 * d0 * d.z - 2 * e0 * d.y;
        h0 = 2 * R * d0 - d0 * d0 - e0 * e0;
        double roots[2];
        int n = solve_quadratic(h2, h1, h0, roots);
        if (h2 < 0) {
            if (n == 0) return;  // h < 0 everywhere
            if (n == 1) {
                clip_linear(h0, h1, ta, tb);  // nearly linear: the other root is far away
            } else {
                double lo = std::fmin(roots[0], roots[1]), hi = std::fmax(roots[0], roots[1]);
                ta = std::fmax(ta, lo);
                tb = std::fmin(tb, hi);
            }
        } else {
            // h linear or constant along a fiber-parallel edge.
            clip_linear(h0, h1, ta, tb);
        }
    }
    if (!(ta <= tb)) return;
    touch_point(c, band, e, ta, r);
    touch_point(c, band, e, tb, r);
    // Stationary points of x(t) +- sqrt(h(t)): h'^2 = 4 dx^2 h.
    const double dx2 = d.x * d.x;
    double roots[2];
    int n = solve_quadratic(h2 * (h2 - dx2), h1 * (h2 - dx2), 0.25 * h1 * h1 - dx2 * h0, roots);
    for (int i = 0; i < n; ++i)
        if (std::isfinite(roots[i])) touch_point(c, band, e, std::clamp(roots[i], ta, tb), r);
}

void push_edge(const CutterShape& c, const Edge& e, Reach& r) {
    // An edge that only reaches the tip height (a wall whose top is exactly at
    // z) touches without cutting in; one that rises above it cuts in, and the
    // touch at its height-z point is the limit of cutting positions.
    if (!(std::fmax(e.a.z, e.a.z + e.d.z) > e.z0)) return;
    switch (c.kind) {
        case CutterKind::Flat: push_edge_band(c, e, Band::Cylinder, 0.0, kInf, r); break;
        case CutterKind::Ball:
            push_edge_band(c, e, Band::Sphere, 0.0, c.radius, r);
            push_edge_band(c, e, Band::Cylinder, c.radius, kInf, r);
            break;
        case CutterKind::Bull:
            push_edge_band(c, e, Band::Torus, 0.0, c.corner_radius, r);
            push_edge_band(c, e, Band::Cylinder, c.corner_radius, kInf, r);
            break;
        case CutterKind::V: {
            double top = c.profile_top();
            push_edge_band(c, e, Band::Cone, 0.0, top, r);
            push_edge_band(c, e, Band::Cylinder, top, kInf, r);
            break;
        }
        case CutterKind::TaperedBall: {
            double ht = c.taper_start_height(), top = c.profile_top();
            push_edge_band(c, e, Band::Sphere, 0.0, ht, r);
            push_edge_band(c, e, Band::Cone, ht, top, r);
            push_edge_band(c, e, Band::Cylinder, top, kInf, r);
            break;
        }
    }
}

// The point of the cutter (tip at the origin) farthest along m, for m pointing
// downwards (m.z < 0; the shaft has no top, so upward directions never touch).
Vec3 support_point(const CutterShape& c, Vec3 m) {
    double mxy = std::hypot(m.x, m.y);
    Vec3 u = mxy > 0 ? Vec3{m.x / mxy, m.y / mxy, 0} : Vec3{0, 0, 0};
    switch (c.kind) {
        case CutterKind::Flat: return u * c.radius;
        case CutterKind::Ball: return Vec3{0, 0, c.radius} + m * c.radius;
        case CutterKind::Bull: return Vec3{0, 0, c.corner_radius} + u * (c.radius - c.corner_radius) + m * c.corner_radius;
        case CutterKind::V:
            if (m.z < -std::sin(c.half_angle)) return Vec3{0, 0, 0};
            return u * c.radius + Vec3{0, 0, c.profile_top()};
        case CutterKind::TaperedBall:
            // the tip ball while m is within the ball's band, else the flank's
            // top (the flank is straight, so its support is an end)
            if (m.z <= -std::sin(c.half_angle)) return Vec3{0, 0, c.corner_radius} + m * c.corner_radius;
            return u * c.radius + Vec3{0, 0, c.profile_top()};
    }
    return {};
}

bool inside_triangle(const Vec3 p[3], Vec3 n, Vec3 q) {
    // Project along the dominant normal axis.
    double ax = std::fabs(n.x), ay = std::fabs(n.y), az = std::fabs(n.z);
    auto proj = [&](Vec3 v) {
        if (az >= ax && az >= ay) return Vec2{v.x, v.y};
        if (ax >= ay) return Vec2{v.y, v.z};
        return Vec2{v.z, v.x};
    };
    Vec2 a = proj(p[0]), b = proj(p[1]), cc = proj(p[2]), x = proj(q);
    double total = cross(b - a, cc - a);
    if (total == 0) return false;
    double s = total > 0 ? 1.0 : -1.0;
    double tol = -1e-12 * std::fabs(total);
    return s * cross(b - a, x - a) >= tol && s * cross(cc - b, x - b) >= tol && s * cross(a - cc, x - cc) >= tol;
}

}  // namespace

double section_radius(const CutterShape& c, double dz) {
    if (dz < 0) return -1;
    switch (c.kind) {
        case CutterKind::Flat: return c.radius;
        case CutterKind::Ball: return dz >= c.radius ? c.radius : band_radius(c, Band::Sphere, dz);
        case CutterKind::Bull: return dz >= c.corner_radius ? c.radius : band_radius(c, Band::Torus, dz);
        case CutterKind::V: return dz >= c.profile_top() ? c.radius : band_radius(c, Band::Cone, dz);
        case CutterKind::TaperedBall:
            if (dz >= c.profile_top()) return c.radius;
            return dz <= c.taper_start_height() ? band_radius(c, Band::Sphere, dz) : band_radius(c, Band::Cone, dz);
    }
    return c.radius;
}

void push_triangle(const CutterShape& c, const Vec3 p[3], double y0, double z0, double& lo, double& hi) {
    Reach r;
    for (int i = 0; i < 3; ++i) {
        double dz = p[i].z - z0;
        if (dz <= 0) continue;
        double rho = section_radius(c, dz);
        double ey = p[i].y - y0;
        double w2 = rho * rho - ey * ey;
        if (w2 < 0) continue;
        double w = std::sqrt(w2);
        r.add(p[i].x - w);
        r.add(p[i].x + w);
        if (w > kGraze) r.deep = true;
    }
    for (int i = 0; i < 3; ++i) {
        const Vec3& a = p[i];
        const Vec3& b = p[(i + 1) % 3];
        push_edge(c, Edge{a, b - a, y0, z0}, r);
    }
    // Facet: the cutter resting against the plane with its support point inside the triangle.
    Vec3 n = cross(p[1] - p[0], p[2] - p[0]);
    double len = norm(n);
    if (len > 0) {
        n = n / len;
        if (std::fabs(n.z) > 1e-12 && std::fabs(n.x) > 1e-12) {
            Vec3 m = n.z < 0 ? n : -n;
            Vec3 s = support_point(c, m);
            double x = (dot(n, p[0]) - n.y * y0 - n.z * z0 - dot(n, s)) / n.x;
            Vec3 q{x + s.x, y0 + s.y, z0 + s.z};
            if (q.z - z0 >= 0 && inside_triangle(p, n, q)) {
                r.add(x);
                r.deep = true;
            }
        }
    }
    // Only grazing touches (the cutter's side along an edge parallel to the
    // fiber at exactly its reach, say): touching without cutting in.
    if (!r.deep) return;
    lo = std::fmin(lo, r.lo);
    hi = std::fmax(hi, r.hi);
}

namespace {

// The union of closed intervals found so far, sorted and disjoint.
class IntervalUnion {
public:
    // Whether [lo, hi] lies inside one interval of the union.
    bool covers(double lo, double hi) const {
        auto it = std::upper_bound(v_.begin(), v_.end(), lo, [](double x, const Interval& iv) { return x < iv.lo; });
        if (it == v_.begin()) return false;
        --it;
        return it->lo <= lo && hi <= it->hi;
    }
    void add(Interval iv) {
        // first interval whose hi reaches iv.lo, last whose lo is within iv.hi
        auto first = std::lower_bound(v_.begin(), v_.end(), iv.lo,
                                      [](const Interval& a, double x) { return a.hi < x; });
        auto last = first;
        while (last != v_.end() && last->lo <= iv.hi) {
            iv.lo = std::fmin(iv.lo, last->lo);
            iv.hi = std::fmax(iv.hi, last->hi);
            ++last;
        }
        first = v_.erase(first, last);
        v_.insert(first, iv);
    }
    std::vector<Interval> take() { return std::move(v_); }

private:
    std::vector<Interval> v_;
};

}  // namespace

std::vector<Interval> fiber_intervals(const Surface& surface, const CutterShape& c, FiberAxis axis, double coord,
                                      double z0) {
    return fiber_intervals_window(surface, c, axis, coord, z0, -kInf, kInf);
}

std::vector<Interval> fiber_intervals_window(const Surface& surface, const CutterShape& c, FiberAxis axis,
                                             double coord, double z0, double w_lo, double w_hi) {
    const double R = c.radius;
    const bool along_y = axis == FiberAxis::Y;
    IntervalUnion found;
    const auto& tris = surface.triangles();
    // A triangle (or tree node) reaches at most R beyond its footprint along the fiber, so one
    // whose reach lies inside what is already found cannot change the union: skip it.
    auto along = [&](const Box3& b, double& lo, double& hi) {
        lo = (along_y ? b.lo.y : b.lo.x) - R;
        hi = (along_y ? b.hi.y : b.hi.x) + R;
    };
    auto near = [&](const Box3& b) {
        if (!(b.hi.z > z0)) return false;
        if (along_y) return b.lo.x <= coord + R && b.hi.x >= coord - R;
        return b.lo.y <= coord + R && b.hi.y >= coord - R;
    };
    surface.tree().walk(
        [&](const TriangleTree::Node& node) {
            if (!near(node.box)) return false;
            double lo, hi;
            along(node.box, lo, hi);
            if (hi < w_lo || lo > w_hi) return false;
            return !found.covers(lo, hi);
        },
        [&](std::uint32_t ti) {
            const Triangle& t = tris[ti];
            Vec3 p[3];
            for (int k = 0; k < 3; ++k) p[k] = along_y ? Vec3{t.p[k].y, t.p[k].x, t.p[k].z} : t.p[k];
            double zmax = std::fmax(p[0].z, std::fmax(p[1].z, p[2].z));
            if (!(zmax > z0)) return;
            double ymin = std::fmin(p[0].y, std::fmin(p[1].y, p[2].y));
            double ymax = std::fmax(p[0].y, std::fmax(p[1].y, p[2].y));
            if (ymin > coord + R || ymax < coord - R) return;
            double xmin = std::fmin(p[0].x, std::fmin(p[1].x, p[2].x));
            double xmax = std::fmax(p[0].x, std::fmax(p[1].x, p[2].x));
            if (xmax + R < w_lo || xmin - R > w_hi) return;
            if (found.covers(xmin - R, xmax + R)) return;
            double lo = kInf, hi = -kInf;
            push_triangle(c, p, coord, z0, lo, hi);
            if (hi - lo > kMinInterval) found.add({lo, hi});
        });
    return found.take();
}

}  // namespace intaglio::waterline
