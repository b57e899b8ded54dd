// Outline preparation: raw closed loops (from text, curves, SVG or DXF) ->
// clean, non-crossing, nested and consistently oriented loops, the input the
// Voronoi diagram, offsets and V-carve work on.
//
// What cleaning does, in order, for each loop:
//  1. non-finite coordinates raise InputError naming the loop and point;
//  2. repeated points (closer than `eps`, including a closing point equal to
//     the first) and so zero-length segments are dropped;
//  3. spikes are removed: a vertex where the outline doubles back on itself
//     (the two segments at it are collinear within eps and point in opposite
//     directions: a -> b -> a'), and collinear vertices that lie within eps of
//     the chord of their neighbours (they carry no shape and only add sites);
//     this repeats until nothing changes, so a hair-thin sliver collapses;
//  4. a loop left with fewer than 3 vertices or an area below eps^2 raises
//     InputError (it cannot bound anything).
// Then every pair of segments (same loop, non-adjacent, or different loops) is
// checked. Tiny self-touches and touches between loops (a vertex within eps of
// a segment it is not adjacent to, without a proper crossing) are cleaned: the
// vertex moves 1000 eps straight away from that segment (to its neighbours'
// side if it lies exactly on it) and the check runs again, up to 8 rounds. A
// proper crossing, or a touch that does not go away (edges lying on each
// other), raises InputError naming both loops (by input index), the segments
// and the point ("loop 3 crosses or touches itself at (12.5, 4.25) (segments
// 17 and 40 ...)").
//
// Nesting is even-odd: a loop inside k other loops has depth k; even depth
// bounds material (an outer boundary, made counter-clockwise), odd depth is a
// hole (made clockwise). So the material is always on the left of a loop.
#pragma once
#include <cstddef>
#include <vector>

#include "geometry/vec.hpp"

namespace intaglio::offset {

using Loop = std::vector<Vec2>;

struct PreparedOutlines {
    std::vector<Loop> loops;   // cleaned and oriented: material on the left
    std::vector<int> source;   // input index of each loop
    std::vector<int> depth;    // nesting depth (0: not inside any other loop)
    std::vector<int> parent;   // index (into loops) of the innermost loop containing it, -1 if none
    double eps = 0;            // the merge distance that was used
};

// eps <= 0 picks 1e-9 of the largest coordinate magnitude (at least 1e-9 mm).
PreparedOutlines prepare_outlines(const std::vector<Loop>& raw, double eps = 0);

// Signed area (positive when counter-clockwise).
double signed_area(const Loop& loop);

// Even-odd test of a point against one closed loop (boundary points: either answer).
bool point_in_loop(const Loop& loop, Vec2 p);

}  // namespace intaglio::offset
