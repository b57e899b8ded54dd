// Exact sign of the 2D orientation determinant for double inputs: a fast
// floating-point filter, then exact expansion arithmetic (error-free sums and
// fused-multiply-add products) when the filter cannot decide.
#pragma once
#include <cmath>

#include "geometry/vec.hpp"

namespace intaglio::voronoi {

namespace detail {
inline void two_sum(double a, double b, double& s, double& e) {
    s = a + b;
    double bv = s - a;
    double av = s - bv;
    e = (a - av) + (b - bv);
}
inline void two_prod(double a, double b, double& p, double& e) {
    p = a * b;
    e = std::fma(a, b, -p);
}
// h = e + b for a nonoverlapping expansion e of n terms (increasing magnitude);
// zero terms are dropped. Returns the length of h (at most n + 1).
inline int grow_expansion(const double* e, int n, double b, double* h) {
    double q = b;
    int k = 0;
    for (int i = 0; i < n; ++i) {
        double s, err;
        two_sum(q, e[i], s, err);
        if (err != 0) h[k++] = err;
        q = s;
    }
    if (q != 0) h[k++] = q;
    return k;
}
}  // namespace detail

// +1 if a, b, c turn counter-clockwise, -1 clockwise, 0 collinear (exact).
inline int orient2d(Vec2 a, Vec2 b, Vec2 c) {
    double acx = a.x - c.x, bcx = b.x - c.x, acy = a.y - c.y, bcy = b.y - c.y;
    double l = acx * bcy, r = acy * bcx;
    double det = l - r;
    double bound = 4.5e-16 * (std::fabs(l) + std::fabs(r));
    if (det > bound) return 1;
    if (-det > bound) return -1;
    using namespace detail;
    double t[4][2];
    // exact differences as two-term expansions
    two_sum(a.x, -c.x, t[0][0], t[0][1]);
    two_sum(b.y, -c.y, t[1][0], t[1][1]);
    two_sum(a.y, -c.y, t[2][0], t[2][1]);
    two_sum(b.x, -c.x, t[3][0], t[3][1]);
    double h[40], g[40];
    int n = 0;
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) {
            double p, e;
            two_prod(t[0][i], t[1][j], p, e);
            n = grow_expansion(h, n, e, g);
            n = grow_expansion(g, n, p, h);
            two_prod(t[2][i], t[3][j], p, e);
            n = grow_expansion(h, n, -e, g);
            n = grow_expansion(g, n, -p, h);
        }
    if (n == 0) return 0;
    return h[n - 1] > 0 ? 1 : (h[n - 1] < 0 ? -1 : 0);
}

}  // namespace intaglio::voronoi
