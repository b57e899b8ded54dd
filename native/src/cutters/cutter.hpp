// The four cutter shapes as a rotationally symmetric profile around the tool
// axis, tip at height 0. Drop-cutter, waterline and the simulator all take a
// CutterShape; each builds its own tests on the profile.
#pragma once
#include <cmath>
#include <string>

namespace intaglio {

enum class CutterKind { Flat, Ball, Bull, V };

struct CutterShape {
    CutterKind kind = CutterKind::Flat;
    double radius = 0;         // R, mm (half the diameter)
    double corner_radius = 0;  // r: Ball has r = R, Flat r = 0, Bull 0 < r <= R, V 0
    double half_angle = 0;     // V only: half the included angle, radians
    double length = 0;         // cutting length above the tip, mm; above it the shaft (radius R)

    // Height above the tip of the profile at distance d from the axis (0 <= d <= R):
    // the lowest point of the cutter surface at that radius.
    double profile_height(double d) const {
        switch (kind) {
            case CutterKind::Flat: return 0.0;
            case CutterKind::Ball:
            case CutterKind::Bull: {
                double flat = radius - corner_radius;  // radius of the flat bottom
                if (d <= flat) return 0.0;
                double u = d - flat;
                return corner_radius - std::sqrt(std::fmax(0.0, corner_radius * corner_radius - u * u));
            }
            case CutterKind::V: return d / std::tan(half_angle);
        }
        return 0.0;
    }
    // Height of the cutting part's top edge above the tip (where the profile meets R).
    double profile_top() const { return profile_height(radius); }
    const char* name() const {
        switch (kind) {
            case CutterKind::Flat: return "FlatCutter";
            case CutterKind::Ball: return "BallCutter";
            case CutterKind::Bull: return "BullCutter";
            case CutterKind::V: return "VCutter";
        }
        return "Cutter";
    }
};

// Validating constructors: throw InputError naming the bad parameter.
CutterShape make_flat_cutter(double diameter, double length);
CutterShape make_ball_cutter(double diameter, double length);
CutterShape make_bull_cutter(double diameter, double corner_radius, double length);
// angle: the included angle in degrees, 0 < angle < 180.
CutterShape make_v_cutter(double diameter, double angle_degrees, double length);

}  // namespace intaglio
