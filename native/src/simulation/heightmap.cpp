#include "simulation/heightmap.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>

#include "common/errors.hpp"

namespace intaglio {

namespace {

constexpr double kHalfPi = 1.5707963267948966;
constexpr int kBandRows = 16;           // rows per work unit (fixed: results do not depend on threads)
constexpr double kMaxColumns = 4e8;
constexpr double kProbe = 1e-5;         // mm: smallest probe spacing of refine_min
constexpr double kCheck = 1e-6;         // mm: refine_min's final probes either side
constexpr double kPolish = 1e-10;       // mm: golden section's final bracket

// Minimum of a convex function on [lo, hi] by golden section (the fallback).
template <class F>
double golden_min(const F& f, double lo, double hi) {
    const double inv_phi = 0.6180339887498949;
    double x1 = hi - inv_phi * (hi - lo), x2 = lo + inv_phi * (hi - lo);
    double f1 = f(x1), f2 = f(x2);
    double best = std::fmin(std::fmin(f(lo), f(hi)), std::fmin(f1, f2));
    while (hi - lo > kPolish) {
        if (f1 <= f2) {
            hi = x2; x2 = x1; f2 = f1;
            x1 = hi - inv_phi * (hi - lo); f1 = f(x1);
            best = std::fmin(best, f1);
        } else {
            lo = x1; x1 = x2; f1 = f2;
            x2 = lo + inv_phi * (hi - lo); f2 = f(x2);
            best = std::fmin(best, f2);
        }
    }
    return best;
}

// One step towards the minimum of the convex function f on [lo, hi] near w:
// three probes delta apart around w (moved inside the interval), the vertex
// of the parabola through them (one Newton step from the differences), and w
// itself; returns the lowest value and sets v to where it is (the vertex or
// the best probe). Every value is f at a real point, so the result is never
// below min f; it is above it by the parabola's error, tiny where f is smooth.
template <class F>
double parabola_step(const F& f, double w, double delta, double lo, double hi, double& v) {
    double best = f(w);
    v = w;
    if (hi - lo < 1e-15) return best;
    delta = std::fmin(delta, 0.5 * (hi - lo));
    double c = std::clamp(w, lo + delta, hi - delta);
    double p1 = c - delta, p3 = c + delta;
    double f1 = f(p1), f2 = c == w ? best : f(c), f3 = f(p3);
    best = std::fmin(best, std::fmin(f2, std::fmin(f1, f3)));
    double curvature = f1 - 2 * f2 + f3;
    if (curvature > 1e-300) {
        v = c + 0.5 * delta * (f1 - f3) / curvature;
    } else {
        v = f1 < f3 ? lo : hi;  // straight: the lower end
    }
    v = std::clamp(v, lo, hi);
    double fv = f(v);
    if (fv > best) v = f1 < f3 ? (f1 < f2 ? p1 : c) : (f3 < f2 ? p3 : c);
    return std::fmin(best, fv);
}

// Two rounds of parabola_step: the second around the first's vertex with
// probes as far apart as the first step moved (where f is far from a
// parabola, e.g. near a ball's rim, one step is not enough).
template <class F>
double refine_min(const F& f, double w, double delta, double lo, double hi) {
    double v = w;
    double best = parabola_step(f, w, delta, lo, hi, v);
    double moved = std::fabs(v - w);
    if (moved > 1e-12) best = std::fmin(best, parabola_step(f, v, std::fmax(0.1 * kProbe, std::fmin(delta, moved)), lo, hi, v));
    // Check: where f is far from a parabola (a cone's tip, a move as steep as
    // a V flank) the steps can stop short; then a probe kCheck away is lower
    // and golden section on the side it points to finishes the job.
    double fl = v - kCheck >= lo ? f(v - kCheck) : INFINITY, fr = v + kCheck <= hi ? f(v + kCheck) : INFINITY;
    if (fl < best - 1e-12) return std::fmin(best, golden_min(f, lo, v));
    if (fr < best - 1e-12) return std::fmin(best, golden_min(f, v, hi));
    return best;
}

// lambda(theta, n): where along the chord |w| <= W(n) a move of slope tan(theta)
// cuts a column at distance n from its line lowest (see the header).
class SlopeTable {
public:
    static constexpr int kTheta = 91;  // 0..90 degrees
    static constexpr int kN = 33;      // 0..R

    explicit SlopeTable(const CutterShape& c) : c_(c), R_(c.radius) {
        for (int t = 0; t < kTheta; ++t) {
            for (int k = 0; k < kN; ++k) lam_[t][k] = t == kTheta - 1 ? 1.0 : solve(t, k);
        }
    }
    // theta in [0, pi/2], 0 <= n <= R: the interpolated lambda, and the range
    // [lo, hi] of the four table entries around it.
    double lambda(double theta, double n, double& lo, double& hi) const {
        double ft = std::clamp(theta / kHalfPi, 0.0, 1.0) * (kTheta - 1);
        double fn = std::clamp(n / R_, 0.0, 1.0) * (kN - 1);
        int t = std::min(int(ft), kTheta - 2), k = std::min(int(fn), kN - 2);
        double a = ft - t, b = fn - k;
        double l00 = lam_[t][k], l01 = lam_[t][k + 1], l10 = lam_[t + 1][k], l11 = lam_[t + 1][k + 1];
        lo = std::fmin(std::fmin(l00, l01), std::fmin(l10, l11));
        hi = std::fmax(std::fmax(l00, l01), std::fmax(l10, l11));
        return (1 - a) * ((1 - b) * l00 + b * l01) + a * ((1 - b) * l10 + b * l11);
    }

private:
    double solve(int t, int k) const {
        // theta = 0 is solved for a hair of slope: any lambda is optimal on a
        // level move only where the profile is flat, and this picks the one
        // the limit of rising slopes picks, so the table is continuous there.
        double theta = t == 0 ? 1e-7 : kHalfPi * t / (kTheta - 1);
        double m = std::tan(theta);
        double n = k == kN - 1 ? R_ * (1 - 1e-9) : R_ * k / (kN - 1);
        double W = std::sqrt(std::fmax(0.0, R_ * R_ - n * n));
        auto g = [&](double lam) {
            double w = lam * W;
            double rho = std::fmin(R_, std::sqrt(w * w + n * n));
            return -m * w + c_.profile_height(rho);
        };
        // golden section on [0, 1]: a rising move cuts lowest ahead of its tip
        const double inv_phi = 0.6180339887498949;
        double lo = 0, hi = 1;
        double x1 = hi - inv_phi * (hi - lo), x2 = lo + inv_phi * (hi - lo);
        double g1 = g(x1), g2 = g(x2);
        for (int it = 0; it < 64; ++it) {
            if (g1 <= g2) {
                hi = x2; x2 = x1; g2 = g1;
                x1 = hi - inv_phi * (hi - lo); g1 = g(x1);
            } else {
                lo = x1; x1 = x2; g1 = g2;
                x2 = lo + inv_phi * (hi - lo); g2 = g(x2);
            }
        }
        double best = 0.5 * (lo + hi), gb = g(best);
        // the ends are candidates too (a flat end or a cone steeper than the move)
        if (g(0.0) < gb) best = 0.0, gb = g(0.0);
        if (g(1.0) < gb) best = 1.0;
        return best;
    }

    const CutterShape& c_;
    double R_;
    double lam_[kTheta][kN];
};

struct Move {
    double ax, ay, az;  // start tip (the lower end for a vertical move)
    double ux, uy;      // unit XY direction (0 for a vertical move)
    double L, m;        // XY length, dz / L
    double theta;       // atan |m|
    bool still;         // no XY travel: the cutter at rest at (ax, ay, az)
    int j0, j1;         // rows it reaches
};

Move make_move(const double* a, const double* b, double R, double ymin, double dy, int ny) {
    Move mv{};
    double vx = b[0] - a[0], vy = b[1] - a[1], vz = b[2] - a[2];
    double L = std::hypot(vx, vy);
    mv.ax = a[0]; mv.ay = a[1]; mv.az = a[2];
    if (!(L > 1e-12)) {
        mv.still = true;
        mv.az = std::fmin(a[2], b[2]);
    } else {
        mv.ux = vx / L; mv.uy = vy / L; mv.L = L; mv.m = vz / L;
        mv.theta = std::atan(std::fabs(mv.m));
    }
    double ylo = std::fmin(a[1], b[1]) - R, yhi = std::fmax(a[1], b[1]) + R;
    mv.j0 = std::max(0, int(std::ceil((ylo - ymin) / dy - 1e-9)));
    mv.j1 = std::min(ny - 1, int(std::floor((yhi - ymin) / dy + 1e-9)));
    return mv;
}

// The x-interval where the line at height y meets the move's footprint (a
// capsule of radius R around the XY segment); false when it misses.
bool row_span(const Move& mv, double R, double y, double& lo, double& hi) {
    lo = INFINITY; hi = -INFINITY;
    auto disc = [&](double cx, double cy) {
        double d = y - cy;
        if (std::fabs(d) > R) return;
        double h = std::sqrt(std::fmax(0.0, R * R - d * d));
        lo = std::fmin(lo, cx - h);
        hi = std::fmax(hi, cx + h);
    };
    disc(mv.ax, mv.ay);
    if (mv.still) return lo <= hi;
    disc(mv.ax + mv.ux * mv.L, mv.ay + mv.uy * mv.L);
    // the strip 0 <= s <= L, |n| <= R, with s = px ux + py uy, n = -px uy + py ux
    double py = y - mv.ay;
    double slo = -INFINITY, shi = INFINITY;
    auto constrain = [&](double coef, double offset, double low, double high) {
        // low <= coef * px + offset <= high
        if (std::fabs(coef) < 1e-15) {
            if (offset < low || offset > high) slo = INFINITY, shi = -INFINITY;
            return;
        }
        double p1 = (low - offset) / coef, p2 = (high - offset) / coef;
        if (p1 > p2) std::swap(p1, p2);
        slo = std::fmax(slo, p1);
        shi = std::fmin(shi, p2);
    };
    constrain(mv.ux, py * mv.uy, 0.0, mv.L);
    constrain(-mv.uy, py * mv.ux, -R, R);
    if (slo <= shi) {
        lo = std::fmin(lo, mv.ax + slo);
        hi = std::fmax(hi, mv.ax + shi);
    }
    return lo <= hi;
}

}  // namespace

HeightMap::HeightMap(double xmin, double ymin, double xmax, double ymax, double top, double bottom,
                     double resolution)
    : xmin_(xmin), ymin_(ymin), xmax_(xmax), ymax_(ymax), top_(top), bottom_(bottom) {
    for (double v : {xmin, ymin, xmax, ymax, top, bottom})
        if (!std::isfinite(v)) throw InputError("height map: the stock box has a coordinate that is not finite");
    if (!(xmax > xmin)) throw InputError("height map: stock max x (" + num(xmax) + ") must be greater than its min (" + num(xmin) + ")");
    if (!(ymax > ymin)) throw InputError("height map: stock max y (" + num(ymax) + ") must be greater than its min (" + num(ymin) + ")");
    if (!(top > bottom)) throw InputError("height map: stock top (" + num(top) + ") must be above its bottom (" + num(bottom) + ")");
    if (!std::isfinite(resolution) || resolution <= 0)
        throw InputError("height map: resolution must be a positive number of mm, got " + num(resolution));
    double fx = std::ceil((xmax - xmin) / resolution - 1e-9) + 1, fy = std::ceil((ymax - ymin) / resolution - 1e-9) + 1;
    if (fx * fy > kMaxColumns)
        throw InputError("height map: " + num(xmax - xmin) + " x " + num(ymax - ymin) + " mm at resolution " +
                         num(resolution) + " mm needs too many columns; use a coarser resolution");
    nx_ = int(std::max(2.0, fx));
    ny_ = int(std::max(2.0, fy));
    dx_ = (xmax - xmin) / (nx_ - 1);
    dy_ = (ymax - ymin) / (ny_ - 1);
    h_.assign(std::size_t(nx_) * std::size_t(ny_), top);
}

void HeightMap::cut(const CutterShape& cutter, const std::vector<Path>& paths, int threads, Progress* progress) {
    const double R = cutter.radius;
    if (!(R > 0) || !std::isfinite(R)) throw InputError("height map cut: the cutter radius must be positive");
    std::vector<Move> moves;
    for (std::size_t p = 0; p < paths.size(); ++p) {
        const double* pts = paths[p].points;
        std::size_t n = paths[p].count;
        for (std::size_t k = 0; k < 3 * n; ++k)
            if (!std::isfinite(pts[k]))
                throw InputError("height map cut: path " + std::to_string(p) + " point " + std::to_string(k / 3) +
                                 " is not finite");
        if (n == 1) moves.push_back(make_move(pts, pts, R, ymin_, dy_, ny_));
        for (std::size_t k = 0; k + 1 < n; ++k) moves.push_back(make_move(pts + 3 * k, pts + 3 * k + 3, R, ymin_, dy_, ny_));
    }
    if (moves.size() >= std::numeric_limits<std::uint32_t>::max())
        throw InputError("height map cut: too many moves in one call");
    const SlopeTable table(cutter);
    const int bands = (ny_ + kBandRows - 1) / kBandRows;
    std::vector<std::vector<std::uint32_t>> bucket(static_cast<std::size_t>(bands));
    for (std::size_t i = 0; i < moves.size(); ++i) {
        if (moves[i].j0 > moves[i].j1) continue;
        for (int b = moves[i].j0 / kBandRows; b <= moves[i].j1 / kBandRows; ++b) bucket[std::size_t(b)].push_back(std::uint32_t(i));
    }
    if (progress) progress->set_total(std::size_t(bands));
    parallel_for(std::size_t(bands), 1, threads, progress, [&](std::size_t begin, std::size_t end) {
        for (std::size_t b = begin; b < end; ++b) {
            int r0 = int(b) * kBandRows, r1 = std::min(ny_ - 1, r0 + kBandRows - 1);
            for (std::uint32_t mi : bucket[b]) {
                const Move& mv = moves[mi];
                const double sign = mv.m < 0 ? -1.0 : 1.0;
                for (int j = std::max(r0, mv.j0); j <= std::min(r1, mv.j1); ++j) {
                    double y = this->y(j), lo, hi;
                    if (!row_span(mv, R, y, lo, hi)) continue;
                    int i0 = std::max(0, int(std::ceil((lo - xmin_) / dx_ - 1e-9)));
                    int i1 = std::min(nx_ - 1, int(std::floor((hi - xmin_) / dx_ + 1e-9)));
                    double* row = h_.data() + std::size_t(j) * std::size_t(nx_);
                    double py = y - mv.ay;
                    for (int i = i0; i <= i1; ++i) {
                        double px = x(i) - mv.ax, z;
                        if (mv.still) {
                            double rho = std::sqrt(px * px + py * py);
                            if (rho > R) continue;
                            z = mv.az + cutter.profile_height(rho);
                        } else {
                            double s = px * mv.ux + py * mv.uy;
                            double n = std::fabs(-px * mv.uy + py * mv.ux);
                            if (n > R) continue;
                            double W = std::sqrt(std::fmax(0.0, R * R - n * n));
                            double wlo = std::fmax(s - mv.L, -W), whi = std::fmin(s, W);
                            if (wlo > whi) continue;
                            // A bound from below first: the lowest tip on the chord with the
                            // cutter's height at the chord's nearest point; most moves that
                            // pass a column do not lower it below what others did.
                            double wnear = std::clamp(0.0, wlo, whi);
                            double tip_low = mv.az + mv.m * (mv.m > 0 ? s - whi : s - wlo);
                            if (tip_low + cutter.profile_height(std::fmin(R, std::sqrt(wnear * wnear + n * n))) >= row[i])
                                continue;
                            double llo, lhi;
                            double lam = table.lambda(mv.theta, n, llo, lhi);
                            auto z_of = [&](double w) {
                                double rho = std::fmin(R, std::sqrt(w * w + n * n));
                                return mv.az + mv.m * (s - w) + cutter.profile_height(rho);
                            };
                            double w = std::clamp(sign * lam * W, wlo, whi);
                            double delta = std::fmax(kProbe, 0.5 * (lhi - llo) * W);
                            z = refine_min(z_of, w, delta, wlo, whi);
                            if (z < row[i]) row[i] = std::fmax(z, bottom_);
                            continue;
                        }
                        if (z < row[i]) row[i] = std::fmax(z, bottom_);
                    }
                }
            }
        }
    });
}

void HeightMap::drop(const CutterShape& cutter, const double* xy, std::size_t n, double* out, int threads,
                     Progress* progress, bool spread) const {
    const double R = cutter.radius;
    if (!(R > 0) || !std::isfinite(R)) throw InputError("height map drop: the cutter radius must be positive");
    for (std::size_t k = 0; k < 2 * n; ++k)
        if (!std::isfinite(xy[k])) throw InputError("height map drop: point " + std::to_string(k / 2) + " is not finite");
    if (progress) progress->set_total(n);
    parallel_for(n, 256, threads, progress, [&](std::size_t begin, std::size_t end) {
        for (std::size_t q = begin; q < end; ++q) {
            double qx = xy[2 * q], qy = xy[2 * q + 1];
            double best = -INFINITY;
            // spread: a column's material may reach up to its neighbours (a wall between
            // two columns can be anywhere between them), so distances shrink by a spacing
            const double sx = spread ? dx_ : 0.0, sy = spread ? dy_ : 0.0;
            int j0 = std::max(0, int(std::ceil((qy - R - sy - ymin_) / dy_ - 1e-9)));
            int j1 = std::min(ny_ - 1, int(std::floor((qy + R + sy - ymin_) / dy_ + 1e-9)));
            for (int j = j0; j <= j1; ++j) {
                double py = std::fmax(0.0, std::fabs(y(j) - qy) - sy);
                double half = std::sqrt(std::fmax(0.0, R * R - py * py)) + sx;
                int i0 = std::max(0, int(std::ceil((qx - half - xmin_) / dx_ - 1e-9)));
                int i1 = std::min(nx_ - 1, int(std::floor((qx + half - xmin_) / dx_ + 1e-9)));
                const double* row = h_.data() + std::size_t(j) * std::size_t(nx_);
                for (int i = i0; i <= i1; ++i) {
                    double px = std::fmax(0.0, std::fabs(x(i) - qx) - sx);
                    double rho = std::sqrt(px * px + py * py);
                    if (rho > R) continue;
                    double z = row[i] - cutter.profile_height(rho);
                    if (z > best) best = z;
                }
            }
            out[q] = best;
        }
    });
}

void HeightMap::sample(const double* xy, std::size_t n, double* out) const {
    for (std::size_t q = 0; q < n; ++q) {
        double fx = std::clamp((xy[2 * q] - xmin_) / dx_, 0.0, double(nx_ - 1));
        double fy = std::clamp((xy[2 * q + 1] - ymin_) / dy_, 0.0, double(ny_ - 1));
        if (!std::isfinite(fx) || !std::isfinite(fy))
            throw InputError("height map sample: point " + std::to_string(q) + " is not finite");
        int i = std::min(int(fx), nx_ - 2), j = std::min(int(fy), ny_ - 2);
        double a = fx - i, b = fy - j;
        const double* r0 = h_.data() + std::size_t(j) * std::size_t(nx_);
        const double* r1 = r0 + nx_;
        out[q] = (1 - b) * ((1 - a) * r0[i] + a * r0[i + 1]) + b * ((1 - a) * r1[i] + a * r1[i + 1]);
    }
}

}  // namespace intaglio
