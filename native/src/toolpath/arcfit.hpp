// Arc fitting: a dense polyline replaced by a few long lines and XY arcs
// (G1 / G2 / G3), within a tolerance both ways.
//
// Algorithm: a greedy walk. From the current vertex i it finds the last
// vertex j_line that one straight line from P[i] can reach, and the last
// vertex j_arc that one circular arc in the XY plane (at constant Z, or
// helical: Z linear in the swept angle) can reach, each by galloping
// (doubling from the previous element's length, then bisection); it keeps
// the arc when one reaches past j_line, else the line, and goes on from the
// element's end. Every element starts and ends on a (deduplicated) input
// vertex, so the fitted path is continuous and never drifts. The acceptance
// tests are not monotone in j (a longer run can pass where a shorter one
// fails), so the walk finds a long run, not always the longest; whatever it
// returns passed every test below.
//
// Contract, for each element replacing P[i..j] (tol = tolerance):
//  * line: every skipped vertex is within tol of the chord segment (3D), and
//    the vertices advance along the chord: their projections (as fractions
//    of the chord) start no earlier than -tol/|chord|, end no later than
//    1 + tol/|chord|, and never step back by more than tol/|chord|;
//  * arc: the chord is at least 1e-6 mm long in XY; the radius is within
//    [min_radius, max_radius]; seen from the centre every segment turns the
//    same way by more than 1e-12 rad and less than pi - 1e-9 rad, and the
//    whole sweep is at most max_sweep; every vertex, every segment's closest
//    approach to the centre and every segment's midpoint is within tol of the
//    arc (radial and Z error combined at its angle, Z linear in the angle
//    from P[i].z to P[j].z); without `helical`, |P[j].z - P[i].z| <= 1e-9.
//  With the vertex and segment tests the arc point at any angle is within tol
//  of the polyline point at the same angle, and back.
//
// Arc centre: least squares on the perpendicular bisector of the chord (so
// the arc passes exactly through both ends) over the interior vertices and
// all segment midpoints: the exact solution of the linearised (algebraic)
// problem, refined by two Gauss-Newton steps on the geometric distance. A
// polygon cut from a circle at its sagitta is so fitted to the middle of its
// band rather than to its corners.
//
// Dedupe: before fitting, vertices within 1e-7 mm (3D) of the previous kept
// vertex are dropped; the last vertex is always kept (it replaces the last
// kept one when that is a duplicate of it), so closed loops stay closed; a
// polyline that is all one point becomes that one point (no elements).
//
// Numerics and limits:
//  * Tests compare squared distances against tol^2 in float64; lengths below
//    1e-12 (squared) count as zero (a chord of zero length is no line test,
//    a vertex at the centre rejects the arc).
//  * Work is O(L log L) per element of L vertices (each probe re-tests the
//    whole run); single-threaded and deterministic (same bits on every run;
//    the build disables fused multiply-add).
//  * Results match the original numpy fitter (cam/arcfit.py before the
//    engine port) element for element except where a test lands within
//    rounding (~1e-15 relative) of its threshold; centres agree to ~1e-10 of
//    the radius (sums run in another order, and a short arc of large radius
//    amplifies that rounding in its centre: 3 vertices spanning 2 mm of a
//    136 mm circle moved it by 1e-9 mm), sweeps to ~1e-12 rad (measured on
//    1571 arcs of the test strategies: 4e-11 of the radius, 2.5e-13 rad).
#pragma once
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <vector>

#include "geometry/vec.hpp"

namespace intaglio::toolpath {

inline constexpr double kDefaultMaxSweep = 350.0 * std::numbers::pi / 180.0;
inline constexpr double kDedupeDistance = 1e-7;

struct ArcFitSettings {
    double tolerance = 0.01;  // mm, > 0
    bool arcs = true;         // false: lines only
    bool helical = true;      // false: arcs only at constant Z
    bool merge_lines = true;  // false: a segment no arc covers stays as it is
    double min_radius = 0.05;  // mm, 0 < min_radius <= max_radius
    double max_radius = 5000.0;
    double max_sweep = kDefaultMaxSweep;  // radians, in (0, 2 pi)
};

// Element k runs from points[ends[k-1]] (points[0] for k = 0) to
// points[ends[k]]. Arcs: centers[k] the XY centre, ccw[k] the direction seen
// from +Z (1: G3), sweeps[k] the swept angle in radians. Lines: NaN centre,
// ccw 0, sweep 0.
struct FittedPath {
    std::vector<Vec3> points;  // the deduplicated input
    std::vector<std::int64_t> ends;
    std::vector<std::uint8_t> is_arc;
    std::vector<Vec2> centers;
    std::vector<std::uint8_t> ccw;
    std::vector<double> sweeps;
};

// The n vertices xyz[3k..3k+2] without consecutive duplicates (see above).
std::vector<Vec3> dedupe_polyline(const double* xyz, std::size_t n, double eps = kDedupeDistance);

// Fits the polyline of n vertices xyz[3k..3k+2] (mm). Throws InputError for
// a non-finite vertex ("polyline point 7 is not finite") or settings out of
// range (named in the message).
FittedPath fit_polyline(const double* xyz, std::size_t n, const ArcFitSettings& settings);

}  // namespace intaglio::toolpath
