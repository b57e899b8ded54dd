// Arc fitting: the greedy walk, the line and arc acceptance tests (see
// arcfit.hpp for the contract).
#include "toolpath/arcfit.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>
#include <cstdlib>
#include <limits>
#include <optional>
#include <string>

#include "common/errors.hpp"

namespace intaglio::toolpath {
namespace {

constexpr double kTiny = 1e-12;
using std::numbers::pi;

// A float as Python's repr() writes it, so messages read the same from the
// engine as they did from Python ("got 0.0", "got 1e-05", "got nan").
std::string py_float(double v) {
    if (std::isnan(v)) return "nan";
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    char buf[64];
    auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::scientific);
    std::string s(buf, res.ptr);  // shortest round trip: [-]d[.ddd]e[+-]xx
    std::string sign;
    if (s[0] == '-') {
        sign = "-";
        s.erase(0, 1);
    }
    std::size_t e = s.find('e');
    int exp10 = std::atoi(s.c_str() + e + 1);
    std::string digits = s.substr(0, 1) + (e > 2 ? s.substr(2, e - 2) : "");
    if (exp10 < -4 || exp10 >= 16) {
        std::string mant = digits.size() > 1 ? digits.substr(0, 1) + "." + digits.substr(1) : digits;
        std::string ex = std::to_string(std::abs(exp10));
        if (ex.size() < 2) ex = "0" + ex;
        return sign + mant + "e" + (exp10 < 0 ? "-" : "+") + ex;
    }
    if (exp10 < 0) return sign + "0." + std::string(std::size_t(-exp10 - 1), '0') + digits;
    std::size_t point = std::size_t(exp10) + 1;
    if (digits.size() <= point) return sign + digits + std::string(point - digits.size(), '0') + ".0";
    return sign + digits.substr(0, point) + "." + digits.substr(point);
}

void check_settings(const ArcFitSettings& s) {
    if (!(std::isfinite(s.tolerance) && s.tolerance > 0))
        throw InputError("arc fitting tolerance must be a positive number of mm, got " + py_float(s.tolerance));
    if (!(0 < s.min_radius && s.min_radius <= s.max_radius))
        throw InputError("arc radius limits must satisfy 0 < min_radius <= max_radius, got " +
                         py_float(s.min_radius) + ", " + py_float(s.max_radius));
    if (!(0 < s.max_sweep && s.max_sweep < 2 * pi))
        throw InputError("max_sweep must be between 0 and 2*pi radians, got " + py_float(s.max_sweep));
}

// Can one line from P[i] replace P[i..j]? (arcfit.hpp: line)
bool line_ok(const std::vector<Vec3>& P, std::size_t i, std::size_t j, double tol) {
    if (j == i + 1) return true;
    const Vec3 a = P[i];
    const Vec3 d = P[j] - a;
    const double l2 = dot(d, d);
    if (l2 < kTiny) return false;
    const double tol2 = tol * tol;
    const double slack = tol / std::sqrt(l2);
    double t_prev = 0;
    for (std::size_t k = i + 1; k < j; ++k) {
        const Vec3 q = P[k] - a;
        const double t = dot(q, d) / l2;
        const double tc = std::min(std::max(t, 0.0), 1.0);  // to the segment, not the infinite line
        const Vec3 off = q - d * tc;
        if (dot(off, off) > tol2) return false;
        // the vertices advance along the chord (doubling back by at most tol)
        if (k == i + 1 ? t < -slack : t - t_prev < -slack) return false;
        t_prev = t;
    }
    return t_prev <= 1.0 + slack;
}

struct Arc {
    Vec2 center;
    bool ccw;
    double sweep;
};

// The arc through P[i] and P[j] replacing P[i..j], if it passes every test
// of arcfit.hpp. Holds scratch buffers so the walk does not allocate per probe.
class ArcTester {
public:
    ArcTester(const std::vector<Vec3>& P, const ArcFitSettings& s) : P_(P), s_(s) {}
    std::optional<Arc> fit(std::size_t i, std::size_t j);

private:
    std::optional<double> bisector_offset(std::size_t i, std::size_t j, Vec2 mid, Vec2 nrm, double h);
    bool within_tolerance(std::size_t i, std::size_t j, Vec2 c, double r, double sign, double sweep);

    const std::vector<Vec3>& P_;
    const ArcFitSettings& s_;
    std::vector<Vec2> q_;      // fit set relative to the chord midpoint
    std::vector<Vec2> rel_;    // vertices relative to the centre
    std::vector<double> phi_;  // swept angle at each vertex
};

// Least-squares centre on the chord's bisector, as the offset t along nrm
// from the chord midpoint: the linear solve, then two Gauss-Newton steps.
std::optional<double> ArcTester::bisector_offset(std::size_t i, std::size_t j, Vec2 mid, Vec2 nrm, double h) {
    q_.clear();
    for (std::size_t k = i + 1; k < j; ++k) q_.push_back(P_[k].xy() - mid);  // interior vertices
    for (std::size_t k = i; k < j; ++k) q_.push_back((P_[k].xy() + P_[k + 1].xy()) * 0.5 - mid);  // midpoints
    double bb = 0, qaqn = 0;
    for (Vec2 q : q_) {
        const double qn = dot(q, nrm);
        bb += qn * qn;
        qaqn += (dot(q, q) - h * h) * qn;
    }
    bb *= 4.0;
    if (bb <= kTiny) return std::nullopt;
    double t = 2.0 * qaqn / bb;
    for (int step = 0; step < 2; ++step) {
        const double r = std::hypot(h, t);
        double fdf = 0, den = 0;
        for (Vec2 q : q_) {
            const Vec2 d = q - nrm * t;
            const double rho = std::sqrt(dot(d, d));
            if (rho < kTiny) return std::nullopt;
            const double df = -dot(d, nrm) / rho - t / r;
            fdf += (rho - r) * df;
            den += df * df;
        }
        if (den <= kTiny) break;
        t -= fdf / den;
    }
    return t;
}

// The vertex and segment (closest approach, midpoint) tests, with rel_ and
// phi_ filled for P[i..j].
bool ArcTester::within_tolerance(std::size_t i, std::size_t j, Vec2 c, double r, double sign, double sweep) {
    const double z0 = P_[i].z, dz = P_[j].z - z0;
    const double tol2 = s_.tolerance * s_.tolerance;
    for (std::size_t k = i; k <= j; ++k) {
        const Vec2 p = rel_[k - i];
        const double rho = std::sqrt(dot(p, p));
        const double zarc = z0 + dz * (phi_[k - i] / sweep);
        const double ez = P_[k].z - zarc;
        if ((rho - r) * (rho - r) + ez * ez > tol2) return false;
    }
    for (std::size_t k = i; k < j; ++k) {
        const Vec2 p0 = rel_[k - i];
        const Vec2 e = rel_[k - i + 1] - p0;
        const double ee = dot(e, e);
        const double za = P_[k].z, zb = P_[k + 1].z;
        const double foot = std::clamp(-dot(p0, e) / std::max(ee, kTiny), 0.0, 1.0);
        for (double tau : {foot, 0.5}) {
            const Vec2 f = p0 + e * tau;
            const double rf = std::sqrt(dot(f, f));
            double zarc = z0;
            // planar arcs: z0 + 0 * angle is z0, no angle needed
            if (dz != 0) zarc = z0 + dz * ((phi_[k - i] + sign * std::atan2(cross(p0, f), dot(p0, f))) / sweep);
            const double ez = za + tau * (zb - za) - zarc;
            if ((rf - r) * (rf - r) + ez * ez > tol2) return false;
        }
    }
    return true;
}

std::optional<Arc> ArcTester::fit(std::size_t i, std::size_t j) {
    const double z0 = P_[i].z, z1 = P_[j].z;
    if (!s_.helical && std::abs(z1 - z0) > 1e-9) return std::nullopt;
    const Vec2 a = P_[i].xy(), b = P_[j].xy();
    const Vec2 chord = b - a;
    const double length = std::hypot(chord.x, chord.y);
    if (length < 1e-6) return std::nullopt;
    const Vec2 u = chord / length;
    const Vec2 nrm{-u.y, u.x};
    const Vec2 mid = (a + b) * 0.5;
    const double h = 0.5 * length;
    const std::optional<double> t = bisector_offset(i, j, mid, nrm, h);
    if (!t) return std::nullopt;
    const double r = std::hypot(h, *t);
    if (!(s_.min_radius <= r && r <= s_.max_radius)) return std::nullopt;
    const Vec2 c = mid + nrm * *t;
    const double tol2 = s_.tolerance * s_.tolerance;
    rel_.clear();
    for (std::size_t k = i; k <= j; ++k) {
        rel_.push_back(P_[k].xy() - c);
        const double dr = std::sqrt(dot(rel_.back(), rel_.back())) - r;
        if (dr * dr > tol2) return std::nullopt;  // fails the vertex test whatever its Z: skip the angles
    }
    // turning angle of every segment; one direction, each less than half a turn
    phi_.assign(1, 0.0);
    double total = 0;
    for (std::size_t k = 0; k + 1 < rel_.size(); ++k) {
        phi_.push_back(std::atan2(cross(rel_[k], rel_[k + 1]), dot(rel_[k], rel_[k + 1])));
        total += phi_.back();
    }
    const double sign = total > 0 ? 1.0 : -1.0;
    for (std::size_t k = 1; k < phi_.size(); ++k) {
        const double step = phi_[k] * sign;
        if (step <= 1e-12 || step >= pi - 1e-9) return std::nullopt;
        phi_[k] = phi_[k - 1] + step;
    }
    const double sweep = phi_.back();
    if (sweep > s_.max_sweep) return std::nullopt;
    if (!within_tolerance(i, j, c, r, sign, sweep)) return std::nullopt;
    return Arc{c, sign > 0, sweep};
}

// Largest j in [lo, hi] reached by doubling then bisection, given ok(lo),
// first trying lo + guess - 1 (the previous run's length). ok need not be
// monotone; the result satisfies it, and it is the last j that ok accepted.
template <class Ok>
std::size_t gallop(Ok&& ok, std::size_t lo, std::size_t hi, std::int64_t guess) {
    std::size_t good = lo, step = 1;
    std::optional<std::size_t> bad;
    const std::size_t first = std::min<std::size_t>(lo + std::size_t(guess) - 1, hi);
    if (first > lo) {
        if (ok(first)) {
            good = first;
            step = std::size_t(std::max<std::int64_t>(1, guess));
        } else {
            bad = first;
        }
    }
    while (!bad && good < hi) {
        const std::size_t cand = std::min(good + step, hi);
        if (!ok(cand)) {
            bad = cand;
            break;
        }
        good = cand;
        step *= 2;
    }
    if (!bad) return good;
    while (*bad - good > 1) {
        const std::size_t m = (good + *bad) / 2;
        if (ok(m))
            good = m;
        else
            bad = m;
    }
    return good;
}

void push_element(FittedPath& out, std::size_t end, const std::optional<Arc>& arc) {
    out.ends.push_back(std::int64_t(end));
    out.is_arc.push_back(arc ? 1 : 0);
    out.centers.push_back(arc ? arc->center : Vec2{NAN, NAN});
    out.ccw.push_back(arc && arc->ccw ? 1 : 0);
    out.sweeps.push_back(arc ? arc->sweep : 0.0);
}

}  // namespace

std::vector<Vec3> dedupe_polyline(const double* xyz, std::size_t n, double eps) {
    auto at = [xyz](std::size_t k) { return Vec3{xyz[3 * k], xyz[3 * k + 1], xyz[3 * k + 2]}; };
    std::vector<Vec3> out;
    if (n == 0) return out;
    out.push_back(at(0));
    std::size_t last_kept = 0;
    for (std::size_t k = 1; k < n; ++k)
        if (norm(at(k) - out.back()) > eps) {
            out.push_back(at(k));
            last_kept = k;
        }
    if (last_kept != n - 1) {
        // the last vertex was a duplicate: it replaces the last kept one (not the first)
        if (out.size() > 1)
            out.back() = at(n - 1);
        else
            out.push_back(at(n - 1));
    }
    if (out.size() == 2 && norm(out[1] - out[0]) <= eps) out.resize(1);
    return out;
}

FittedPath fit_polyline(const double* xyz, std::size_t n, const ArcFitSettings& s) {
    for (std::size_t k = 0; k < n; ++k)
        if (!std::isfinite(xyz[3 * k]) || !std::isfinite(xyz[3 * k + 1]) || !std::isfinite(xyz[3 * k + 2]))
            throw InputError("polyline point " + std::to_string(k) + " is not finite");
    check_settings(s);
    FittedPath out;
    out.points = dedupe_polyline(xyz, n);
    const std::vector<Vec3>& P = out.points;
    const std::size_t last = P.empty() ? 0 : P.size() - 1;
    ArcTester arcs(P, s);
    std::size_t i = 0;
    std::int64_t guess = 1;  // vertices covered by the previous element
    while (i < last) {
        const std::size_t j_line =
            s.merge_lines ? gallop([&](std::size_t j) { return line_ok(P, i, j, s.tolerance); }, i + 1, last, guess)
                          : i + 1;
        std::optional<Arc> arc;
        std::size_t j = j_line;
        const std::size_t lo = std::max(i + 2, j_line + 1);
        if (s.arcs && j_line < last && lo <= last && (arc = arcs.fit(i, lo))) {
            std::optional<Arc> best = arc;  // the last accepted probe is the gallop's answer
            auto arc_ok = [&](std::size_t jj) {
                std::optional<Arc> a = arcs.fit(i, jj);
                if (a) best = a;
                return a.has_value();
            };
            j = gallop(arc_ok, lo, last, std::max<std::int64_t>(1, guess - std::int64_t(lo - i) + 1));
            arc = best;
        }
        push_element(out, j, arc);
        guess = std::int64_t(j - i);
        i = j;
    }
    return out;
}

}  // namespace intaglio::toolpath
