// Waterline: the closed loops a cutter's tip follows at a constant height z
// without cutting into the surface (the level curves of the drop-cutter
// height field at z).
//
// X fibers (lines y = const) and Y fibers (x = const) are pushed against the
// surface (push_cutter.hpp), giving the intervals where the cutter would
// cut in. The fibers form a grid; the interval ends are the crossings of the
// loops with the grid lines, and the loops are woven cell by cell (each cell
// joins the crossings on its sides with chords, "inside" kept on the left),
// which makes every loop closed and simple and no two loops cross. Where the
// grid cannot tell how to join (two crossings on one cell side, a saddle
// cell), where the loop bends more than the tolerance allows or turns sharply
// beside a long chord, or where a short push across a chord's midpoint finds
// the contour farther than the tolerance from the chord, fibers are inserted
// and the grid is woven again (at most 8 rounds, fibers no closer than
// max(tolerance, sampling / 64)). Features that no fiber and no mid-chord
// probe meets (smaller than the grid's cells) are not seen.
#pragma once
#include <cstddef>
#include <vector>

#include "common/parallel.hpp"
#include "cutters/cutter.hpp"
#include "geometry/surface.hpp"

namespace intaglio::waterline {

struct WaterlineStats {
    std::size_t x_fibers = 0, y_fibers = 0;  // in the final grid
    int rounds = 0;                          // refinement rounds run
    std::size_t node_disagreements = 0;      // grid nodes where the X and Y fibers disagreed (rounding)
    std::size_t dropped_pairs = 0;           // crossing pairs closer than the finest grid could separate
    std::size_t broken_chains = 0;           // chains of chords that did not close (always 0; checked by tests)
};

// Loops at tip height z, each a list of tip positions (x, y), first point not
// repeated. Loops run counter-clockwise around the regions the cutter must
// stay out of (so holes in such a region run clockwise). sampling: spacing of
// the initial fibers (mm); tolerance: largest chord error the refinement
// aims for (mm; fibers get no closer than max(tolerance, sampling / 64)).
// Throws InputError for a non-finite z, non-positive sampling or tolerance,
// an empty surface or a grid too large; Cancelled when progress is cancelled.
// Same result bits at any thread count.
std::vector<std::vector<Vec2>> waterline_loops(const Surface& surface, const CutterShape& cutter, double z,
                                               double sampling, double tolerance, int threads, Progress* progress,
                                               WaterlineStats* stats = nullptr);

}  // namespace intaglio::waterline
