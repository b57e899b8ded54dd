// Signed distance to the solid a cutter sweeps along one straight move.
//
// A cutter is a solid of revolution about the vertical tool axis with its tip
// at height 0; above the cutting part the shaft (radius R) goes up without
// end, so a sweep always reaches through the top of the stock. In the
// meridian half-plane (rho = distance from the axis, z = height above the
// tip) every cutter is a convex region Q, optionally grown by a ball:
//   Flat, Ball, Bull: Q = {rho <= R - r, z >= r} grown by the corner radius r
//                     (Flat r = 0, Ball r = R);
//   V:                Q = {rho cos(a) <= z sin(a), rho <= R}, not grown;
//   TaperedBall:      Q = (the sharp cone of the taper, apex at the tip
//                     ball's centre, grown by the tip radius r) intersected
//                     with {rho <= R}, not grown (the intersection keeps the
//                     sharp edge where the flank meets the shank, which
//                     growing a capped cone would round).
// The 3D solid is convex, so along a move tip(t) = A + t (B - A) the cutter's
// signed distance F(t) = sdf(p - tip(t)) is convex in t and the distance to
// the swept solid is min over t in [0, 1] of F(t). That minimum is found in
// closed form for the ball (distance to a half-strip minus R), for horizontal
// and vertical moves, and otherwise by a bracketing tangent-line/bisection
// search on the convex F that carries a certified lower bound, so a caller
// who only needs to know "is it below tau" can stop early.
//
// Outside the swept solid the value is the exact Euclidean distance; inside
// it is the largest depth of one cutter position (exact for Ball, a close
// lower bound in magnitude for the others); the zero set is exact.
#pragma once
#include <algorithm>
#include <cmath>
#include "cutters/cutter.hpp"
#include "geometry/vec.hpp"

#if defined(__SSE2__) || defined(_M_X64)
#include <emmintrin.h>
#endif

namespace intaglio {

// IEEE square root without the errno bookkeeping std::sqrt carries (which
// keeps compilers from inlining and vectorising it); same bits.
inline double root(double x) {
#if defined(__SSE2__) || defined(_M_X64)
    return _mm_cvtsd_f64(_mm_sqrt_sd(_mm_setzero_pd(), _mm_set_sd(x)));
#else
    return std::sqrt(x);
#endif
}
inline void root8(const double* in, double* out) {
#if defined(__SSE2__) || defined(_M_X64)
    for (int k = 0; k < 8; k += 2) _mm_storeu_pd(out + k, _mm_sqrt_pd(_mm_loadu_pd(in + k)));
#else
    for (int k = 0; k < 8; ++k) out[k] = std::sqrt(in[k]);
#endif
}

struct BallSweep;

class SweepCutter {
public:
    SweepCutter() = default;
    explicit SweepCutter(const CutterShape& shape);

    // Signed distance from a point q (relative to the tip) to the cutter, and
    // its gradient when grad is not null.
    double distance(Vec3 q, Vec3* grad = nullptr) const;

    // Signed distance from p to the solid swept while the tip moves from a to b.
    // If the true value is >= tau the result may be any value >= tau (early
    // exit); otherwise it is the value to about 1e-12 mm. grad (if not null)
    // receives the gradient (unit vector outwards) when the value is below tau.
    double sweep_distance(Vec3 a, Vec3 b, Vec3 p, double tau, Vec3* grad = nullptr) const;

    // A ball's (is_ball) sweep along a..b set up for repeated queries: the same
    // bits as sweep_distance(a, b, p, INFINITY, grad).
    BallSweep ball_sweep_of(Vec3 a, Vec3 b) const;

    // Half-width of the footprint and the height of the cutting part.
    double radius() const { return R_; }
    bool is_ball() const { return ball_; }
    const CutterShape& shape() const { return shape_; }
    // A lower bound of the profile's height above the tip at distance sqrt(rr) from the
    // axis (0 <= rr <= R^2): its height at the start of rr's step (kLowSteps steps in
    // rho^2), rounded down; the profile rises outwards. A quick test of whether a sweep can
    // reach down to a point.
    static constexpr int kLowSteps = 64;
    double profile_low(double rr) const {
        return low_[std::size_t(std::fmin(double(kLowSteps), rr * low_scale_))];
    }

private:
    // 2D signed distance of the meridian region Q (before growing by r_) and
    // its partial derivatives.
    double profile(double rho, double z, double& g_rho, double& g_z) const;
    double ball_sweep(Vec3 a, Vec3 v, Vec3 p, Vec3* grad) const;

    CutterShape shape_{};
    // The tapered ball's meridian region: exact distance (see profile()).
    double tapered_profile(double rho, double z, double& g_rho, double& g_z) const;

    bool v_ = false, ball_ = false, tapered_ = false;
    double R_ = 0, r_ = 0, rho0_ = 0;  // flat/ball/bull: core radius rho0 = R - r, grown by r
    double sin_a_ = 0, cos_a_ = 1, hc_ = 0;  // V, tapered: half angle; V: height of the cone
    double tip_ = 0, top_ = 0;                // tapered: tip radius, height of the flank's top
    float low_[kLowSteps + 1] = {};           // profile_low's table
    double low_scale_ = 0;
};

// One move of a ball cutter (or a bull with r = R) set up for repeated
// queries: the distance to the half-strip {a + (0,0,R) + t (b - a) + s z},
// t in [0, 1], s >= 0, minus R. Exact inside and outside.
struct BallSweep {
    Vec3 base{}, v{};
    double R = 0, L = 0, hx = 0, hy = 0, inv_len2 = 0, zlow = 0;
    bool vertical = true;
    BallSweep() = default;
    BallSweep(Vec3 a, Vec3 b, double radius) : base(a + Vec3{0, 0, radius}), v(b - a), R(radius) {
        double uu = v.x * v.x + v.y * v.y;
        vertical = !(uu > 1e-24);
        zlow = std::fmin(0.0, v.z);
        if (!vertical) {
            L = std::sqrt(uu);
            hx = v.x / L;
            hy = v.y / L;
            inv_len2 = 1.0 / (uu + v.z * v.z);
        }
    }
    double operator()(Vec3 p, Vec3* grad = nullptr) const {
        Vec3 c = p - base;
        Vec3 diff;
        if (vertical) {
            diff = {c.x, c.y, c.z - (c.z > zlow ? c.z : zlow)};
        } else {
            double s = c.x * hx + c.y * hy;
            double dn = -c.x * hy + c.y * hx;
            double zp = c.z;
            double cs = s, cz = zp;
            if (!(s >= 0 && s <= L && zp * L >= s * v.z)) {
                double tau = (s * L + zp * v.z) * inv_len2;
                tau = tau < 0 ? 0 : (tau > 1 ? 1 : tau);
                cs = tau * L;
                cz = tau * v.z;
                double best = (s - cs) * (s - cs) + (zp - cz) * (zp - cz);
                if (s < 0) {
                    double lz = zp > 0 ? zp : 0.0;
                    double dl = s * s + (zp - lz) * (zp - lz);
                    if (dl < best) { cs = 0; cz = lz; }
                } else if (s > L) {
                    double rz = zp > v.z ? zp : v.z;
                    double dr = (s - L) * (s - L) + (zp - rz) * (zp - rz);
                    if (dr < best) { cs = L; cz = rz; }
                }
            }
            double ds = s - cs, dz = zp - cz;
            if (!grad) return root(dn * dn + (ds * ds + dz * dz)) - R;
            diff = {ds * hx - dn * hy, ds * hy + dn * hx, dz};
        }
        double dist = root(diff.x * diff.x + diff.y * diff.y + diff.z * diff.z);
        if (grad) *grad = dist > 0 ? diff / dist : Vec3{0, 0, 1};
        return dist - R;
    }
    // Eight queries at once, branch-free so the compiler can vectorise; the
    // same values as operator() without a gradient.
    void eval8(const double* x, const double* y, const double* z, double* out) const {
        eval8_impl<false>(x, y, z, out, nullptr);
    }
    // eval8 (the same values in out) and, in slope, the L1 norm |gx| + |gy| + |gz|
    // of the gradient at each point (sqrt(3) where the point is inside the
    // half-strip). The half-strip is convex, so its distance is a convex
    // function and lies above its tangent planes: over a cube of half-edge e
    // centred on a point, the value is at least out - e * slope.
    void eval8_slope(const double* x, const double* y, const double* z, double* out, double* slope) const {
        eval8_impl<true>(x, y, z, out, slope);
    }
    template <bool kSlope>
    void eval8_impl(const double* x, const double* y, const double* z, double* out, double* slope) const {
        double sq[8];
        double gx[8], gy[8], gz[8];
        if (vertical) {
            for (int k = 0; k < 8; ++k) {
                double cx = x[k] - base.x, cy = y[k] - base.y, cz = z[k] - base.z;
                double dz = cz - (cz > zlow ? cz : zlow);
                sq[k] = cx * cx + cy * cy + dz * dz;
                if constexpr (kSlope) {
                    gx[k] = std::fabs(cx);
                    gy[k] = std::fabs(cy);
                    gz[k] = std::fabs(dz);
                }
            }
            root8(sq, out);
            if constexpr (kSlope)
                for (int k = 0; k < 8; ++k)
                    slope[k] = out[k] > 0 ? (gx[k] + gy[k] + gz[k]) / out[k] : 1.7320508075688772;
            for (int k = 0; k < 8; ++k) out[k] -= R;
            return;
        }
        const double inf = INFINITY;
        for (int k = 0; k < 8; ++k) {
            double cx = x[k] - base.x, cy = y[k] - base.y, zp = z[k] - base.z;
            double s = cx * hx + cy * hy;
            double dn = -cx * hy + cy * hx;
            double tau = (s * L + zp * v.z) * inv_len2;
            tau = tau < 0 ? 0 : (tau > 1 ? 1 : tau);
            double bs = s - tau * L, bz = zp - tau * v.z;
            double best = bs * bs + bz * bz;
            double lz = zp - (zp > 0 ? zp : 0.0);
            double dl = s < 0 ? s * s + lz * lz : inf;
            double sr = s - L, rz = zp - (zp > v.z ? zp : v.z);
            double dr = s > L ? sr * sr + rz * rz : inf;
            if constexpr (kSlope) {
                // the in-plane offset from the nearest point, as best picks it
                double es = bs, ez = bz;
                if (dl < best) { es = s; ez = lz; }
                if (dr < (dl < best ? dl : best)) { es = sr; ez = rz; }
                bool in = s >= 0 && s <= L && zp * L >= s * v.z;
                es = in ? 0.0 : es;
                ez = in ? 0.0 : ez;
                gx[k] = std::fabs(es * hx - dn * hy);
                gy[k] = std::fabs(es * hy + dn * hx);
                gz[k] = std::fabs(ez);
            }
            best = dl < best ? dl : best;
            best = dr < best ? dr : best;
            bool inside = s >= 0 && s <= L && zp * L >= s * v.z;
            double in2 = inside ? 0.0 : best;
            sq[k] = dn * dn + in2;
        }
        root8(sq, out);
        if constexpr (kSlope)
            for (int k = 0; k < 8; ++k)
                slope[k] = out[k] > 0 ? (gx[k] + gy[k] + gz[k]) / out[k] : 1.7320508075688772;
        for (int k = 0; k < 8; ++k) out[k] -= R;
    }
};

// Signed distance to an axis-aligned box (negative inside) and its gradient.
inline double box_distance(Vec3 lo, Vec3 hi, Vec3 p, Vec3* grad = nullptr) {
    Vec3 c = (lo + hi) * 0.5, h = (hi - lo) * 0.5;
    double d[3] = {std::fabs(p.x - c.x) - h.x, std::fabs(p.y - c.y) - h.y, std::fabs(p.z - c.z) - h.z};
    double s[3] = {p.x >= c.x ? 1.0 : -1.0, p.y >= c.y ? 1.0 : -1.0, p.z >= c.z ? 1.0 : -1.0};
    if (d[0] > 0 || d[1] > 0 || d[2] > 0) {
        double o[3] = {std::max(d[0], 0.0), std::max(d[1], 0.0), std::max(d[2], 0.0)};
        double n = root(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]);
        if (grad) *grad = {s[0] * o[0] / n, s[1] * o[1] / n, s[2] * o[2] / n};
        return n;
    }
    int k = 0;
    if (d[1] > d[k]) k = 1;
    if (d[2] > d[k]) k = 2;
    if (grad) {
        *grad = {0, 0, 0};
        if (k == 0) grad->x = s[0];
        else if (k == 1) grad->y = s[1];
        else grad->z = s[2];
    }
    return d[k];
}


}  // namespace intaglio
