// The toroidal (bull-nose) cutter against an infinite line, by the offset
// ellipse: see offset_ellipse.cpp for the geometry.
#pragma once

namespace intaglio::dropcutter {

// A direction in the plane given by a "diangle" in [0, 4): the point of the
// diamond |x| + |y| = 1 reached by walking counter-clockwise from (1, 0),
// normalised to unit length. 0 -> (1, 0), 1 -> (0, 1), 2 -> (-1, 0), 3 -> (0, -1).
// Monotone in angle, and needs no trigonometry.
struct Direction {
    double s, t;  // cos and sin of the angle
};
Direction diangle_direction(double diangle);

// Canonical frame: the cutter location at the origin, the line parallel to
// the X axis at y = d (0 <= d <= radius), rising with slope m = dz/dx (not 0).
// ring = R - r (major radius), tube = r (corner radius).
// Returns the X coordinate (in this frame) of the point of the line the torus
// touches when dropped onto it from above, and sets tip_rise to the height of
// the tip above z_line(0) at that contact. The caller re-evaluates the contact
// on the real edge, so the tip rise is used only by tests.
double torus_line_contact_x(double d, double m, double ring, double tube, double* tip_rise = nullptr);

}  // namespace intaglio::dropcutter
