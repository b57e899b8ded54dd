#include "simulation/sweep.hpp"

#include <algorithm>
#include <cmath>

namespace intaglio {

SweepCutter::SweepCutter(const CutterShape& shape) : shape_(shape) {
    R_ = shape.radius;
    switch (shape.kind) {
        case CutterKind::Flat: r_ = 0; break;
        case CutterKind::Ball: r_ = shape.radius; ball_ = true; break;
        case CutterKind::Bull: r_ = shape.corner_radius; break;
        case CutterKind::V:
            v_ = true;
            r_ = 0;
            sin_a_ = std::sin(shape.half_angle);
            cos_a_ = std::cos(shape.half_angle);
            hc_ = R_ * cos_a_ / sin_a_;
            break;
        case CutterKind::TaperedBall:
            tapered_ = true;
            r_ = 0;
            tip_ = shape.corner_radius;
            sin_a_ = std::sin(shape.half_angle);
            cos_a_ = std::cos(shape.half_angle);
            top_ = shape.profile_top();
            break;
    }
    if (!v_ && !tapered_) {
        rho0_ = std::max(0.0, R_ - r_);
        if (rho0_ == 0.0) ball_ = true;  // a bull with r = R is a ball
    }
    low_scale_ = kLowSteps / (R_ * R_);
    for (int i = 0; i <= kLowSteps; ++i) {
        const double p = shape.profile_height(std::fmin(R_, std::sqrt(i / low_scale_)));
        float f = float(p);
        if (double(f) > p) f = std::nextafter(f, -INFINITY);
        low_[i] = f;
    }
}

// Region = A n {rho <= R}, A = the cone K (apex at the ball centre (0, tip),
// half angle a) grown by the tip radius, whose distance is K's less the tip.
// Inside both it is the larger of the two distances (exact for convex sets);
// outside, the nearest point is A's (when it lies within rho <= R) or on the
// shank's line above the flank's top, the nearer of the two.
double SweepCutter::tapered_profile(double rho, double z, double& g_rho, double& g_z) const {
    const double w = z - tip_;                       // height above the apex
    const double along = rho * sin_a_ + w * cos_a_;  // along the flank from the apex
    double dk, kr, kz;                               // distance to K, its gradient
    if (along > 0) {
        dk = rho * cos_a_ - w * sin_a_;
        kr = cos_a_;
        kz = -sin_a_;
    } else {
        dk = root(rho * rho + w * w);
        kr = dk > 0 ? rho / dk : 0.0;
        kz = dk > 0 ? w / dk : -1.0;
    }
    const double da = dk - tip_, ds = rho - R_;
    if (da <= 0 && ds <= 0) {
        if (da > ds) {
            g_rho = kr; g_z = kz;
            return da;
        }
        g_rho = 1; g_z = 0;
        return ds;
    }
    // the shank's line from the flank's top upwards
    const double sz = std::max(z, top_);
    double d = root(ds * ds + (z - sz) * (z - sz));
    double cr = R_, cz = sz;
    if (da > 0 && rho - da * kr <= R_ && da < d) {  // A's nearest point, within the shank radius
        d = da;
        cr = rho - da * kr;
        cz = z - da * kz;
    }
    if (d > 0) {
        g_rho = (rho - cr) / d;
        g_z = (z - cz) / d;
    } else {
        g_rho = 1; g_z = 0;
    }
    return d;
}

double SweepCutter::profile(double rho, double z, double& g_rho, double& g_z) const {
    if (tapered_) return tapered_profile(rho, z, g_rho, g_z);
    if (!v_) {
        double a = rho - rho0_, b = r_ - z;
        if (a <= 0 && b <= 0) {
            if (a > b) {
                g_rho = 1; g_z = 0;
                return a;
            }
            g_rho = 0; g_z = -1;
            return b;
        }
        double ax = std::max(a, 0.0), bx = std::max(b, 0.0);
        double n = root(ax * ax + bx * bx);
        g_rho = ax / n;
        g_z = -bx / n;
        return n;
    }
    double s1 = rho * cos_a_ - z * sin_a_, s2 = rho - R_;
    if (s1 <= 0 && s2 <= 0) {
        if (s1 > s2) {
            g_rho = cos_a_; g_z = -sin_a_;
            return s1;
        }
        g_rho = 1; g_z = 0;
        return s2;
    }
    // Outside. Where the nearest point lies inside the shaft line or the cone
    // segment, the distance and direction are those of that line, taken from
    // the line's equation: the difference to the foot point loses all its
    // digits as the point nears the surface, and edge crossings sit on it.
    if (z >= hc_ && s2 > 0) {  // beside the shaft
        g_rho = 1; g_z = 0;
        return s2;
    }
    double s = (rho * R_ + z * hc_) / (R_ * R_ + hc_ * hc_);
    if (s > 0 && s < 1) {  // over the cone
        g_rho = cos_a_; g_z = -sin_a_;
        return s1;
    }
    double cr = s <= 0 ? 0.0 : R_, cz = s <= 0 ? 0.0 : hc_;  // below the apex, or off the rim
    double d = root((rho - cr) * (rho - cr) + (z - cz) * (z - cz));
    if (d > 0) {
        g_rho = (rho - cr) / d;
        g_z = (z - cz) / d;
    } else {
        g_rho = 1; g_z = 0;
    }
    return d;
}

double SweepCutter::distance(Vec3 q, Vec3* grad) const {
    double rho = root(q.x * q.x + q.y * q.y);
    double gr = 0, gz = 0;
    double g = profile(rho, q.z, gr, gz);
    if (grad) {
        if (rho > 0) *grad = {gr * q.x / rho, gr * q.y / rho, gz};
        else *grad = {0, 0, gz != 0 ? gz : 1.0};
    }
    return g - r_;
}

double SweepCutter::ball_sweep(Vec3 a, Vec3 v, Vec3 p, Vec3* grad) const {
    return BallSweep(a, a + v, r_)(p, grad);
}

BallSweep SweepCutter::ball_sweep_of(Vec3 a, Vec3 b) const { return BallSweep(a, a + (b - a), r_); }

double SweepCutter::sweep_distance(Vec3 a, Vec3 b, Vec3 p, double tau, Vec3* grad) const {
    Vec3 v = b - a;
    if (ball_) return ball_sweep(a, v, p, grad);
    const Vec3 q0 = p - a;
    const double uu = v.x * v.x + v.y * v.y;
    auto F = [&](double t, double& dF) {
        double qx = q0.x - t * v.x, qy = q0.y - t * v.y, z = q0.z - t * v.z;
        double rho = root(qx * qx + qy * qy);
        double gr = 0, gz = 0;
        double g = profile(rho, z, gr, gz);
        double drho = rho > 0 ? -(qx * v.x + qy * v.y) / rho : 0.0;
        dF = gr * drho - gz * v.z;
        return g;
    };
    double t;
    if (!(uu > 1e-24)) {
        t = v.z > 0 ? 0.0 : 1.0;  // the tip's lowest point reaches deepest
    } else {
        double t0 = std::clamp((q0.x * v.x + q0.y * v.y) / uu, 0.0, 1.0);
        if (v.z == 0) {
            t = t0;
        } else {
            // Before t0 (v.z < 0) or after it (v.z > 0) the axis nears and the tip sinks
            // (or the reverse), so F is monotone there: the minimum lies on the other side.
            double lo = v.z < 0 ? t0 : 0.0, hi = v.z < 0 ? 1.0 : t0;
            double dlo, dhi;
            double flo = F(lo, dlo);
            if (dlo >= 0 || hi <= lo) {
                t = lo;
            } else {
                double fhi = F(hi, dhi);
                if (dhi <= 0) {
                    t = hi;
                } else {
                    // Convex F: tangents at both ends bound the minimum from below; the
                    // secant on F' picks the next point, bisection when it stalls.
                    double width_before = hi - lo;
                    t = flo < fhi ? lo : hi;
                    for (int it = 0; it < 200; ++it) {
                        double best = std::min(flo, fhi);
                        double tx = (fhi - flo + dlo * lo - dhi * hi) / (dlo - dhi);
                        tx = std::clamp(tx, lo, hi);
                        double lb = std::min(best, flo + dlo * (tx - lo));
                        if (lb - r_ >= tau) return lb - r_;
                        t = flo < fhi ? lo : hi;
                        if (best - lb <= 1e-12 || hi - lo <= 1e-15) break;
                        double tm;
                        if ((it % 3) == 2 && hi - lo > 0.5 * width_before) {
                            tm = 0.5 * (lo + hi);
                        } else {
                            tm = lo - dlo * (hi - lo) / (dhi - dlo);
                            double guard = 1e-3 * (hi - lo);
                            tm = std::clamp(tm, lo + guard, hi - guard);
                        }
                        if ((it % 3) == 2) width_before = hi - lo;
                        double dm;
                        double fm = F(tm, dm);
                        if (dm == 0) {
                            t = tm;
                            break;
                        }
                        if (dm < 0) { lo = tm; flo = fm; dlo = dm; }
                        else { hi = tm; fhi = fm; dhi = dm; }
                    }
                }
            }
        }
    }
    Vec3 q = q0 - v * t;
    return distance(q, grad);
}

}  // namespace intaglio
