// Push-cutter: slide a cutter with its tip at height z along a fiber (a line
// parallel to X or Y) and find the intervals of the fiber where the cutter
// would cut into the surface.
//
// The cutter is its profile up to radius R and a cylinder of radius R above
// it without end (the same model as drop-cutter), so "the cutter at (x, y)
// with its tip at z overlaps the surface" is exactly "the drop-cutter height
// at (x, y) is above z": waterline loops are the level curves of the
// drop-cutter height field.
//
// Per triangle the cutter and the triangle are convex, so the positions on a
// fiber where they overlap form one interval. Its ends are positions where the
// cutter touches the triangle: at a vertex, inside an edge, or inside the
// facet. Every candidate we compute is a position where the cutter touches
// some point of the triangle (so it lies in the closed interval), and the set
// of candidates contains both ends, so the interval is [min, max] of the
// candidates. Edges are handled per band of the profile (the curved or conical
// cutting part, then the cylinder; the tapered ball has three: tip sphere,
// cone, cylinder): within a band the reach of the cutter is a
// smooth concave function along the edge, whose extremes are at band or reach
// limits or at stationary points. For the flat, ball, V and tapered ball
// cutters and the cylinder those come from quadratics; for the torus of a bull cutter they are
// found by a bracketed search on the concave functions.
#pragma once
#include <vector>

#include "cutters/cutter.hpp"
#include "geometry/surface.hpp"

namespace intaglio::waterline {

struct Interval {
    double lo, hi;
};

enum class FiberAxis { X, Y };

// The radius of the cutter's horizontal section at height dz above the tip.
double section_radius(const CutterShape& c, double dz);

// Extends [lo, hi] (start with lo = +inf, hi = -inf) by the positions along the
// fiber y = y0 (local frame: the fiber runs along local x) at tip height z0
// where the cutter touches triangle p.
void push_triangle(const CutterShape& c, const Vec3 p[3], double y0, double z0, double& lo, double& hi);

// Sorted, disjoint, merged intervals along one fiber. axis X: the fiber is the
// line y = coord, intervals in x; axis Y: x = coord, intervals in y. Touching
// without cutting in (zero-length intervals, the tip resting on a level facet
// at exactly z) is not an interval.
std::vector<Interval> fiber_intervals(const Surface& surface, const CutterShape& c, FiberAxis axis, double coord,
                                      double z0);

// The same, exact inside the window [lo, hi] along the fiber (only triangles
// whose reach overlaps the window are pushed; intervals may extend beyond it).
std::vector<Interval> fiber_intervals_window(const Surface& surface, const CutterShape& c, FiberAxis axis,
                                             double coord, double z0, double lo, double hi);

}  // namespace intaglio::waterline
