// The stock as a height field: one column of material per grid point over the
// stock's XY rectangle, its top lowered by the cutters that sweep over it.
// This is the stock "as the earlier operations of a job leave it" that rest
// machining and depth-safe finishing ask about; the narrow-band Stock
// (stock.hpp) is the simulator for pictures.
//
// Grid. nx x ny columns at x_i = xmin + i dx, y_j = ymin + j dy, both ends
// included, dx, dy <= resolution. Every column starts at `top` and is never
// lowered below `bottom` (material under the stock does not exist).
//
// Cutting. A move is the tip going linearly from a to b; the cutter is its
// profile (CutterShape::profile_height, any kind) up to radius R, the shaft
// above. A column at distance rho <= R from the tip is cut down to
// tip_z + profile_height(rho); a move lowers each column to the lowest such
// height over the move. In the move's frame (s along its XY direction, n
// across, m = dz / XY length) that height is
//     z(w) = z_a + m (s - w) + profile_height(sqrt(w^2 + n^2)),
// w = s - (tip's position along the move) in [s - L, s] and |w| <= W(n) =
// sqrt(R^2 - n^2). For a profile that is convex and non-decreasing in rho
// (flat, ball, bull, V, a ball with a cone), z is convex in w, and its
// unconstrained minimiser on [-W, W] is lambda(m, n) W, with lambda depending
// on the slope and n only. lambda is tabulated per cutter over the slope
// angle atan|m| (1 degree) and n (R / 32) by golden-section search. A column
// first gets a bound from below (the lowest tip on its chord plus the
// profile at the chord's nearest point) and is skipped when that is no lower
// than its top; otherwise w starts at the interpolated lambda W (clamped to
// the move's interval), two parabola steps through probes refine it, and two
// probes 1e-6 mm either side check it (golden section finishes where they
// find lower ground: a cone's tip, a move as steep as a V flank). Every w is
// a real tip position, so a column is never below the true swept surface (it
// never shows less material than is left); it is above it by the steps'
// error, measured below 3e-8 mm against tests/engine/test_heightmap.py's
// reference for flat, ball, bull and V cutters.
//
// The result is a minimum over moves, so it does not depend on the order of
// the moves nor on the thread count: rows are processed in fixed bands, each
// band by one thread, every band applying the moves that reach it.
//
// Queries. drop(): the lowest tip height at which a cutter at (x, y) touches
// no column (max over the columns within R of top - profile_height(rho); -inf
// where no column is within R): the height map's own drop-cutter, from which
// the depth a tip at z would cut is drop - z; with `spread`, a safe bound of
// it that allows for walls between columns. sample(): bilinear column
// heights (clamped to the rectangle).
//
// Limits: the material between columns is not represented (features narrower
// than the spacing are lost); a column is a vertical line, so an undercut is
// not represented either. Up to 4e8 columns.
#pragma once
#include <cstddef>
#include <vector>

#include "common/parallel.hpp"
#include "cutters/cutter.hpp"

namespace intaglio {

class HeightMap {
public:
    HeightMap(double xmin, double ymin, double xmax, double ymax, double top, double bottom, double resolution);

    // Cut with a cutter whose tip moves linearly through the points of each
    // path (n x 3 each; one point: the cutter at rest there). All paths are
    // one call so the cutter's table is built once.
    struct Path {
        const double* points;
        std::size_t count;
    };
    void cut(const CutterShape& cutter, const std::vector<Path>& paths, int threads, Progress* progress);

    // Tip heights (n) at which the cutter at each (x, y) rests on the columns.
    // spread: each column's material is taken to reach one spacing around it
    // (in x and y), so a wall between two columns is seen where it may be at
    // the latest: never below the drop onto any material consistent with the
    // columns (a safe bound for depths of cut), above the plain drop by the
    // profile's rise over one spacing.
    void drop(const CutterShape& cutter, const double* xy, std::size_t n, double* out, int threads,
              Progress* progress, bool spread = false) const;
    // Bilinear column height at each (x, y) (outside the rectangle: its nearest edge).
    void sample(const double* xy, std::size_t n, double* out) const;

    int nx() const { return nx_; }
    int ny() const { return ny_; }
    double x(int i) const { return xmin_ + dx_ * i; }
    double y(int j) const { return ymin_ + dy_ * j; }
    double dx() const { return dx_; }
    double dy() const { return dy_; }
    double top() const { return top_; }
    double bottom() const { return bottom_; }
    double xmin() const { return xmin_; }
    double ymin() const { return ymin_; }
    double xmax() const { return xmax_; }
    double ymax() const { return ymax_; }
    // Column tops, row-major: index j * nx + i.
    const std::vector<double>& heights() const { return h_; }
    std::vector<double>& heights() { return h_; }

private:
    double xmin_, ymin_, xmax_, ymax_, top_, bottom_;
    double dx_ = 0, dy_ = 0;
    int nx_ = 0, ny_ = 0;
    std::vector<double> h_;
};

}  // namespace intaglio
