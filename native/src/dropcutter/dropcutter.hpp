// Drop-cutter: lower a cutter along -Z at each XY location until it touches
// the surface; the result is the tip height (the cutter location's z).
#pragma once
#include <cstddef>
#include <cstdint>

#include "common/parallel.hpp"
#include "cutters/cutter.hpp"
#include "geometry/surface.hpp"

namespace intaglio {

struct DropCutterOutput {
    double* z = nullptr;               // n tip heights (required)
    double* contact = nullptr;         // n x 3 contact points, NaN where none (optional)
    std::int8_t* kind = nullptr;       // n contact kinds, dropcutter::ContactKind (optional)
};

// xy: n x 2 cutter locations (mm). floor: a level plane under everything;
// where the surface does not hold the cutter above it, the tip rests at floor
// (kind 0). -inf means no floor. Throws InputError for non-finite xy, a NaN or
// +inf floor, or a surface without usable triangles; Cancelled when progress
// is cancelled. The same input gives the same bits at any thread count.
void drop_cutter(const Surface& surface, const CutterShape& cutter, const double* xy, std::size_t n,
                 double floor, int threads, Progress* progress, DropCutterOutput out);

}  // namespace intaglio
