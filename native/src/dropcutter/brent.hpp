// Brent's root finder (inverse quadratic interpolation, secant and bisection
// steps; R. P. Brent, "Algorithms for Minimization without Derivatives", 1973).
// Needs a bracket [a, b] with f(a) and f(b) of opposite signs (or one zero).
#pragma once
#include <cmath>
#include <limits>
#include <utility>

namespace intaglio::dropcutter {

// Returns x in [a, b] with |x - root| <= about 2 * (4 eps |x| + tol).
// fa, fb: f(a), f(b), already evaluated by the caller (who checked the bracket).
template <class F>
double brent_root(F&& f, double a, double b, double fa, double fb, double tol, int max_iterations = 100) {
    if (fa == 0) return a;
    if (fb == 0) return b;
    const double eps = std::numeric_limits<double>::epsilon();
    // b is the best estimate so far, a the previous one, c the point that
    // keeps the root bracketed between b and c.
    double c = a, fc = fa;
    double step = b - a, prev_step = step;
    for (int it = 0; it < max_iterations; ++it) {
        if ((fb > 0) == (fc > 0)) {  // root is between a and b: reset c to a
            c = a;
            fc = fa;
            step = prev_step = b - a;
        }
        if (std::fabs(fc) < std::fabs(fb)) {  // keep b the better end
            a = b; b = c; c = a;
            fa = fb; fb = fc; fc = fa;
        }
        const double tol1 = 2 * eps * std::fabs(b) + 0.5 * tol;
        const double half = 0.5 * (c - b);
        if (std::fabs(half) <= tol1 || fb == 0) return b;
        if (std::fabs(prev_step) >= tol1 && std::fabs(fa) > std::fabs(fb)) {
            // try interpolation: secant with two points, inverse quadratic with three
            double p, q;
            const double s = fb / fa;
            if (a == c) {
                p = 2 * half * s;
                q = 1 - s;
            } else {
                const double qa = fa / fc, r = fb / fc;
                p = s * (2 * half * qa * (qa - r) - (b - a) * (r - 1));
                q = (qa - 1) * (r - 1) * (s - 1);
            }
            if (p > 0)
                q = -q;
            else
                p = -p;
            // accept the interpolation only if it stays well inside the bracket
            // and shrinks faster than bisection would
            if (2 * p < std::fmin(3 * half * q - std::fabs(tol1 * q), std::fabs(prev_step * q))) {
                prev_step = step;
                step = p / q;
            } else {
                step = half;
                prev_step = step;
            }
        } else {
            step = half;
            prev_step = step;
        }
        a = b;
        fa = fb;
        b += std::fabs(step) > tol1 ? step : (half > 0 ? tol1 : -tol1);
        fb = f(b);
    }
    return b;
}

}  // namespace intaglio::dropcutter
