// Signed distance to the solid a cutter sweeps along one straight move.
//
// A cutter is a solid of revolution about the vertical tool axis with its tip
// at height 0; above the cutting part the shaft (radius R) goes up without
// end, so a sweep always reaches through the top of the stock. In the
// meridian half-plane (rho = distance from the axis, z = height above the
// tip) every cutter is a convex region Q, optionally grown by a ball:
//   Flat, Ball, Bull: Q = {rho <= R - r, z >= r} grown by the corner radius r
//                     (Flat r = 0, Ball r = R);
//   V:                Q = {rho cos(a) <= z sin(a), rho <= R}, not grown.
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
#include "cutters/cutter.hpp"
#include "geometry/vec.hpp"

namespace intaglio {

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

    // Half-width of the footprint and the height of the cutting part.
    double radius() const { return R_; }
    const CutterShape& shape() const { return shape_; }

private:
    // 2D signed distance of the meridian region Q (before growing by r_) and
    // its partial derivatives.
    double profile(double rho, double z, double& g_rho, double& g_z) const;
    double ball_sweep(Vec3 a, Vec3 v, Vec3 p, Vec3* grad) const;

    CutterShape shape_{};
    bool v_ = false, ball_ = false;
    double R_ = 0, r_ = 0, rho0_ = 0;  // flat/ball/bull: core radius rho0 = R - r, grown by r
    double sin_a_ = 0, cos_a_ = 1, hc_ = 0;  // V: half angle, height of the cone
};

// Signed distance to an axis-aligned box (negative inside) and its gradient.
double box_distance(Vec3 lo, Vec3 hi, Vec3 p, Vec3* grad = nullptr);

}  // namespace intaglio
