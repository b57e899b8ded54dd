#include "cutters/cutter.hpp"

#include <numbers>

#include "common/errors.hpp"

namespace intaglio {

namespace {

void check_common(const char* what, double diameter, double length) {
    if (!std::isfinite(diameter) || diameter <= 0)
        throw InputError(std::string(what) + ": diameter must be a positive number of mm, got " + num(diameter));
    if (!std::isfinite(length) || length <= 0)
        throw InputError(std::string(what) + ": cutting length must be a positive number of mm, got " + num(length));
}

}  // namespace

CutterShape make_flat_cutter(double diameter, double length) {
    check_common("FlatCutter", diameter, length);
    return {CutterKind::Flat, diameter / 2, 0.0, 0.0, length};
}

CutterShape make_ball_cutter(double diameter, double length) {
    check_common("BallCutter", diameter, length);
    return {CutterKind::Ball, diameter / 2, diameter / 2, 0.0, length};
}

CutterShape make_bull_cutter(double diameter, double corner_radius, double length) {
    check_common("BullCutter", diameter, length);
    if (!std::isfinite(corner_radius) || corner_radius <= 0)
        throw InputError("BullCutter: corner radius must be a positive number of mm, got " + num(corner_radius));
    if (corner_radius > diameter / 2)
        throw InputError("BullCutter: corner radius " + num(corner_radius) + " mm is larger than the radius " +
                         num(diameter / 2) + " mm");
    return {CutterKind::Bull, diameter / 2, corner_radius, 0.0, length};
}

CutterShape make_v_cutter(double diameter, double angle_degrees, double length) {
    check_common("VCutter", diameter, length);
    if (!std::isfinite(angle_degrees) || angle_degrees <= 0 || angle_degrees >= 180)
        throw InputError("VCutter: included angle must be between 0 and 180 degrees, got " + num(angle_degrees));
    return {CutterKind::V, diameter / 2, 0.0, angle_degrees * std::numbers::pi / 360.0, length};
}

CutterShape make_tapered_ball_cutter(double diameter, double tip_radius, double taper_degrees, double length) {
    check_common("TaperedBallCutter", diameter, length);
    if (!std::isfinite(tip_radius) || tip_radius <= 0)
        throw InputError("TaperedBallCutter: tip radius must be a positive number of mm, got " + num(tip_radius));
    if (!(2 * tip_radius < diameter))
        throw InputError("TaperedBallCutter: diameter " + num(diameter) +
                         " mm (where the taper meets the shank) must be larger than the tip diameter " +
                         num(2 * tip_radius) + " mm");
    if (!std::isfinite(taper_degrees) || taper_degrees <= 0 || taper_degrees >= 90)
        throw InputError("TaperedBallCutter: taper angle per side must be between 0 and 90 degrees, got " +
                         num(taper_degrees));
    return {CutterKind::TaperedBall, diameter / 2, tip_radius, taper_degrees * std::numbers::pi / 180.0, length};
}

}  // namespace intaglio
