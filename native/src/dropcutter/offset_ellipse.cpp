// Dropping a torus (ring radius a = R - r, tube radius r) onto a line.
//
// Touching the line with the tube is the same as touching a cylinder of radius
// r around the line with the tube's centre circle (the "ring"). The ring lies
// in the horizontal plane z = zc (tube centre height = tip + r); that plane
// cuts the cylinder in an ellipse centred on the line's crossing of z = zc,
// with semi-axes
//     A = r sqrt(1 + m^2) / |m|   along the line's direction (X here),
//     B = r                       across it (Y).
// The ring (radius a around the cutter location CL) touches the ellipse from
// outside at a point VCC where their normals agree, so CL = VCC + a * n(VCC),
// n the ellipse's outward unit normal: CL is a point of the offset ellipse.
// The ellipse's centre slides along the line (y = d is known, x is not), so
// we look for the ellipse point whose offset point has y = 0, the cutter
// location's y: a one-dimensional root find. Parametrised by a diangle, the
// offset point's y is d at diangle 0 (normal along +X) and d - R at diangle 3
// (normal along -Y), so [0, 3] brackets a root for Brent's method. The ellipse
// is symmetric about its axes, so the root has a mirror image (x -> -x) that
// puts the centre on the other side of CL: one touches the line with the
// underside of the torus, the other with its top; the higher tip is the drop.
// The contact point on the line is the point nearest to VCC (at distance r).
#include "dropcutter/offset_ellipse.hpp"

#include <cmath>

#include "dropcutter/brent.hpp"

namespace intaglio::dropcutter {

Direction diangle_direction(double da) {
    double x, y;
    if (da < 1) {
        x = 1 - da; y = da;
    } else if (da < 2) {
        x = 1 - da; y = 2 - da;
    } else if (da < 3) {
        x = da - 3; y = 2 - da;
    } else {
        x = da - 3; y = da - 4;
    }
    double len = std::sqrt(x * x + y * y);
    return {x / len, y / len};
}

double torus_line_contact_x(double d, double m, double ring, double tube, double* tip_rise) {
    const double a = ring, r = tube;
    const double sq = std::sqrt(1 + m * m);
    const double A = r * sq / std::fabs(m);
    const double B = r;
    // y of the offset point for the ellipse point at direction (s, t):
    // ellipse point (A s, B t) about the centre, normal (B s, A t) / D.
    auto offset_y = [&](double da) {
        Direction e = diangle_direction(da);
        double D = std::sqrt(B * e.s * B * e.s + A * e.t * A * e.t);
        return d + B * e.t + a * (A * e.t) / D;
    };
    double f0 = d, f3 = d - (B + a);
    double da = brent_root(offset_y, 0.0, 3.0, f0, f3, 1e-13);
    Direction e = diangle_direction(da);
    double D = std::sqrt(B * e.s * B * e.s + A * e.t * A * e.t);
    double abs_s = std::fabs(e.s);
    double abs_nx = std::fabs(B * e.s) / D;
    // Of the mirror pair, the ellipse centre x_e with m * x_e > 0 lifts the
    // tube higher: x_e = sign(m) (|s| A + a |n_x|). Its products with m are
    // bounded even when the line is nearly level and A is huge:
    //     m x_e = |s| r sqrt(1 + m^2) + |m| a |n_x|.
    const double sgn = m > 0 ? 1.0 : -1.0;
    const double m_xe = abs_s * r * sq + std::fabs(m) * a * abs_nx;
    // VCC = CL - a n at the chosen solution, whose normal x is -sign(m)|n_x|.
    const double vcc_x = sgn * a * abs_nx;
    // Nearest point of the line (x, d, z0 + m x) to VCC (vcc_x, ., z0 + m x_e).
    const double x_cc = (vcc_x + m * m_xe) / (1 + m * m);
    if (tip_rise) *tip_rise = m_xe - r;  // tip = zc - r, zc = z0 + m x_e
    return x_cc;
}

}  // namespace intaglio::dropcutter
