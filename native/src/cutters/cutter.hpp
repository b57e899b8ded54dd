// The five cutter shapes as a rotationally symmetric profile around the tool
// axis, tip at height 0. Drop-cutter, waterline and the simulator all take a
// CutterShape; each builds its own tests on the profile.
//
// The tapered ball nose (the relief carving bit) is a ball of the tip radius
// r at the tip and a cone tangent to it, whose flank leans the taper angle
// (per side, measured from the tool axis) outwards, up to the radius R where
// the cone meets the shank (R = half the "diameter": the largest cutting
// diameter). The cone touches the ball at radius r cos(taper), height
// r (1 - sin(taper)); above R the body is the shank (a cylinder of radius R).
#pragma once
#include <cmath>
#include <string>

namespace intaglio {

enum class CutterKind { Flat, Ball, Bull, V, TaperedBall };

struct CutterShape {
    CutterKind kind = CutterKind::Flat;
    double radius = 0;         // R, mm (half the diameter)
    double corner_radius = 0;  // r: Ball has r = R, Flat r = 0, Bull 0 < r <= R, V 0,
                               //    TaperedBall: the tip (ball) radius, 0 < r < R
    double half_angle = 0;     // radians between the flank and the tool axis: V half the
                               // included angle; TaperedBall the taper per side; 0 otherwise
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
            case CutterKind::TaperedBall: {
                double rt = taper_start_radius();
                if (d <= rt) return corner_radius - std::sqrt(std::fmax(0.0, corner_radius * corner_radius - d * d));
                return taper_start_height() + (d - rt) / std::tan(half_angle);
            }
        }
        return 0.0;
    }
    // TaperedBall: where the cone touches the tip ball (radius, height above the tip).
    double taper_start_radius() const { return corner_radius * std::cos(half_angle); }
    double taper_start_height() const { return corner_radius * (1 - std::sin(half_angle)); }
    // Height of the cutting part's top edge above the tip (where the profile meets R).
    double profile_top() const { return profile_height(radius); }
    const char* name() const {
        switch (kind) {
            case CutterKind::Flat: return "FlatCutter";
            case CutterKind::Ball: return "BallCutter";
            case CutterKind::Bull: return "BullCutter";
            case CutterKind::V: return "VCutter";
            case CutterKind::TaperedBall: return "TaperedBallCutter";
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
// Tapered ball nose. diameter: the largest cutting diameter, where the cone
// meets the shank (> 2 tip_radius); tip_radius: the ball at the tip;
// taper_degrees: the taper per side, the angle between the flank and the
// tool axis, 0 < taper < 90 (relief bits: 1-15 degrees).
CutterShape make_tapered_ball_cutter(double diameter, double tip_radius, double taper_degrees, double length);

}  // namespace intaglio
