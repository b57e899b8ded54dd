// The fast stock-removal simulator: a narrow-band signed distance field of the
// remaining material, stored sparsely and adaptively, cut by exact swept
// volumes and contoured into a watertight manifold mesh.
//
// Field. f(p) = max(box(p), -min_i d_i(p)) clamped to [-band, band], where
// box is the stock's signed distance and d_i the signed distance to the
// solid swept by move i (sweep.hpp). f < 0 is material, f >= 0 air. The
// domain is a grid of corners (spacing h = resolution) cut into bricks of
// 8x8x8 corners. Bricks far from the surface hold no values: they are
// uniform material or uniform air (their implied value is -band or +band).
// Only bricks the surface passes near store values, so the field is fine
// only near the surface. Each stored corner also remembers which primitive
// (the box or a move) decides its value; contouring re-evaluates those
// primitives to find exact edge crossings and normals.
//
// Cutting. Moves are bucketed by the bricks their swept solid can reach;
// bricks are then processed in parallel, each applying its own moves: a
// ball's nearest first (by the sweep's distance at the brick's centre, then
// by move; those that cannot reach the brick are dropped), so its corners
// soon hold about their final values (a brick that one ball's sweep holds
// whole, as the shaft over the cut surface holds most bricks a move reaches,
// becomes air at once: the sorted pass would end so too); other cutters' in
// path order (a run of chained descending moves backwards). Within a brick a move descends an
// implicit octree (8^3 -> 4^3 -> 2^3 -> corners), skipping a block when a
// lower bound of the sweep's distance over it proves it can change no
// corner, or filling it with air when the block is entirely inside. The
// bound is the distance at the block's centre less its half-diagonal, for
// the ball the tangent plane there (the distance to the ball's swept solid,
// a convex half-strip grown by R, is convex); it must come nearer than the
// band or, for the ball's 4^3 and 2^3 blocks, than the largest negated value
// the block's corners hold. A corner's value is the largest over the moves
// whatever the order; of moves that give it the same value, it remembers
// the one applied first. The result does not depend on the thread count.
//
// Meshing. Dual contouring with one vertex per connected surface component of a
// cell (so cells with several sheets stay manifold; on a cell face with two
// diagonal material corners the field at the face's centre decides whether they
// join, as a ridge between two passes does, or the air does), placed at the
// minimiser of the component's quadratic error function (kept within half a cell
// of the cell, else the crossings' mean); optional octree simplification merges
// the eight children's QEFs inside a brick (2^3, 4^3, 8^3 cells) while the QEF
// residual stays under `simplify` (mm^2) and the topology-safety tests of Ju et
// al. hold (a cell whose face joins its material corners is not merged). A
// vertex then moves onto the exact surface: Newton steps on the field of the
// primitives deciding the corners around it, each kept only if it brings the
// field nearer zero and stays where the QEF minimiser may be (half a cell around
// a one-sheet cell, a merged cube; for one of a cell's several sheets the box of
// its own crossings, so that it stays on its sheet). A QEF minimiser on a surface
// curved within a cell sits off it; one on a crease, where the field is zero,
// stays. It starts again from the crossings' mean where the minimiser's steps
// stall off the surface (tangent planes meeting far along a curved flank) and
// the mean's get nearer, and is placed again with every move whose sweep can
// reach the vertex's brick where one of them cuts deeper at the point found (a
// swath's edge, a groove between the corners, or a pass whose neighbours' sweeps
// hold every corner around it: decided by no corner). Then no triangle may fold: none
// may face the material side of its grid edge, and none whose three vertices
// have no downward crossing normal (n_z >= -1e-6: a height field, as every
// 3-axis cut surface, vertical walls included) may lean down past the vertical
// (n_z < -1e-6 |n|). Each quad takes the diagonal that keeps its triangles
// facing the edge's air side; a vertex of a folding triangle moves into its cell
// and onto the surface there (from its crossings' mean when that gets nearer),
// then to the mean moved onto the surface; a triangle that still faces down leans
// up to vertical by the least moves of its cells' vertices in xy (then onto the
// surface vertically where it crosses the cell there), and last (a ridge thinner
// than a cell, its vertices on its two flanks) the cells one above the other in
// a folding triangle take one xy, which makes it vertical; a merged vertex that
// still folds, or shares a triangle with a cell's vertex that does, has its cube
// split again.
// Simplification's error is bounded: a merged vertex that the Newton steps do
// not bring within 1e-3 h of the surface of the primitives and moves around it
// (at its placing or after the fold repair moved it) has its cube split, so every
// merged vertex lies on that surface (the cells' own vertices: see Accuracy).
// Accuracy (tests/engine/test_simulation.py against a numpy oracle of the exact
// swept surface, random terrain rasters with every cutter and a window of the
// demo relief's four operations): vertices within 0.1 h of the exact surface,
// simplified or not, except inside ridges and grooves narrower than a cell (V-bit
// passes meeting at its angle, a tapered ball's flanks), which the corners cannot
// sample. The fold repair's leaning and aligning move a vertex off the surface a
// little (within that on 2,900 random terrain jobs). Measured on the whole demo
// relief (issue 14): 1 of 137,000 vertices more than 0.1 h off at 0.25 mm
// simplified (0.22 h), 2 of 980,000 at 0.1 mm (up to 0.16 h), all in grooves
// narrower than a cell. The demo relief has no downward face and no
// vertex more than 0.02 mm below the model, at 0.25 mm simplified (1e-3; deepest
// 0.0093 mm) and at 0.1 mm (deepest 0.0094 mm). Checking every vertex against the
// moves that reach its brick, and placing it again on those found, makes a mesh
// about 30% slower (the 1M-move bench: 12.7 -> 16.6 s). Marching cubes on the
// same field and crossings (and the same faces' resolution) is available for
// comparison.
#pragma once
#include <algorithm>
#include <cstdint>
#include <memory>
#include <vector>

#include "common/parallel.hpp"
#include "cutters/cutter.hpp"
#include "geometry/surface.hpp"
#include "geometry/vec.hpp"
#include "simulation/sweep.hpp"

namespace intaglio {

struct SimMesh {
    std::vector<double> vertices;        // 3 per vertex
    std::vector<std::int32_t> triangles;  // 3 per triangle, counter-clockwise seen from the air
};

class Stock {
public:
    static constexpr int kBrick = 8;  // corners per brick edge
    static constexpr int kBrickCorners = kBrick * kBrick * kBrick;

    Stock(Vec3 lo, Vec3 hi, double resolution);

    // Cut with a cutter whose tip moves linearly through points (n x 3).
    void cut(const CutterShape& cutter, const double* points, std::size_t n, int threads, Progress* progress);

    SimMesh mesh_dual(double simplify, int threads, Progress* progress) const;
    SimMesh mesh_marching_cubes(int threads, Progress* progress) const;

    // The volume the cuts removed from the stock box (mm^3), integrated from the
    // field's exact primitives, not from a mesh. Every swept solid reaches up
    // without end, so over each point (x, y) the material is one interval from
    // the stock's bottom to the lowest underside of the sweeps there; that
    // height is solved exactly (to 1e-12 mm) on kVolumeSamples^2 points per cell
    // (midpoint rule, samples clipped to the box footprint: an uncut box is
    // exact). Every move whose sweep can reach over a cell is asked (those that
    // decide its corners first, the others only where their lowest possible
    // underside is below the tops found), so a groove narrower than a cell, or
    // one that decides no corner at all, still counts.
    // Limits: the midpoint rule's error at h / kVolumeSamples: a groove running
    // along a grid axis aliases (-8 % for a V groove 0.14 mm wide at h = 0.2,
    // all of one narrower than the samples' spacing h / 4); across the grid
    // the samples average (tests: 0.05 mm deep V grooves within 0.2 %). Measured
    // on 10 shallow random-walk grooves of tests/engine/test_simulation.py with
    // every cutter: within 0.5 % of manifold3d at h = 0.1 and 0.2 mm (the ball's
    // +0.2..0.5 % is manifold3d's inscribed polyhedron: a brute-force height
    // field agrees with the field), where the dual-contoured mesh's own volume
    // is off by up to -7.5 % (sub-cell V grooves: one vertex a cell) and +4 %
    // (the tangent planes of a groove curved tighter than a cell meet outside
    // it). Costs about as much as a mesh_dual (0.75 of it on a 20,000-move ball
    // raster at 0.1 mm).
    static constexpr int kVolumeSamples = 4;
    double removed_volume(int threads, Progress* progress) const;

    Vec3 lo() const { return lo_; }
    Vec3 hi() const { return hi_; }
    double resolution() const { return h_; }
    std::size_t move_count() const { return moves_.size(); }
    std::size_t stored_brick_count() const;
    std::size_t memory_bytes() const;
    // Corner counts per axis of the grid.
    int corners(int axis) const { return nc_[axis]; }

    // --- used by the meshing code ---
    struct Brick {
        float value[kBrickCorners];
        std::int32_t prim[kBrickCorners];  // -1 the stock box, >= 0 a move, -2 unknown
        // Bit (x + 4 y + 16 z) set: the 2x2x2 block of corners at (2x, 2y, 2z) is all at
        // +band. Values only ever rise, so a set bit stays true.
        std::uint64_t air_mask = 0;
    };
    float value(int i, int j, int k) const {
        std::size_t b = brick_index(i >> 3, j >> 3, k >> 3);
        const Brick* br = bricks_[b].get();
        if (!br) return air_[b] ? band_ : -band_;
        return br->value[local(i & 7, j & 7, k & 7)];
    }
    std::int32_t prim(int i, int j, int k) const {
        const Brick* br = bricks_[brick_index(i >> 3, j >> 3, k >> 3)].get();
        return br ? br->prim[local(i & 7, j & 7, k & 7)] : -2;
    }
    Vec3 corner_position(int i, int j, int k) const {
        return {origin_.x + h_ * i, origin_.y + h_ * j, origin_.z + h_ * k};
    }
    std::size_t brick_index(int bi, int bj, int bk) const {
        return (std::size_t(bk) * std::size_t(nb_[1]) + std::size_t(bj)) * std::size_t(nb_[0]) + std::size_t(bi);
    }
    static int local(int i, int j, int k) { return (k * kBrick + j) * kBrick + i; }
    const Brick* brick(std::size_t b) const { return bricks_[b].get(); }
    int bricks_along(int axis) const { return nb_[axis]; }
    std::size_t brick_total() const { return bricks_.size(); }
    double band() const { return band_; }

    // The primitives' own signed distance (positive = air side of the primitive,
    // i.e. the field value that primitive alone gives) and its gradient.
    double primitive_field(std::int32_t prim, Vec3 p, Vec3* grad) const;
    // A move of a ball: its primitive_field is -ball_move_sweep(prim)(p, grad) (grad negated), the same bits.
    bool is_ball_move(std::int32_t prim) const { return prim >= 0 && cutters_[moves_[std::size_t(prim)].cutter].is_ball(); }
    BallSweep ball_move_sweep(std::int32_t prim) const {
        const Move& m = moves_[std::size_t(prim)];
        return cutters_[m.cutter].ball_sweep_of(m.a, m.b);
    }
    // The moves whose sweeps can reach over each brick column (the segment's xy box grown by
    // the cutter radius and `margin` mm), in move order: column bj * bricks_along(0) + bi holds
    // list[start[c]] .. list[start[c + 1] - 1].
    void moves_by_column(std::vector<std::uint32_t>& start, std::vector<std::int32_t>& list, double margin = 0) const;
    // The lowest a move's sweep can reach over the xy disc of `radius` around (cx, cy): its
    // lowest tip plus the profile's height at the least distance from its axis (the profile
    // rises outwards); +inf where it cannot reach. A point below it is outside the sweep.
    double lowest_over(std::int32_t prim, double cx, double cy, double radius) const {
        return lowest_over(moves_[std::size_t(prim)], cx, cy, radius);
    }
    // A move's reach over vertical lines, quick to test many points against (the meshing
    // code's scan of the moves near a vertex): may_hold is false only where the point is
    // outside the move's sweep (beyond the cutter's radius from the tip's path in xy, or
    // below the lowest tip plus the profile's height there: SweepCutter::profile_low).
    struct MoveReach {
        double ax = 0, ay = 0, vx = 0, vy = 0, inv_uu = 0;  // the tip's xy path (inv_uu 0: a plunge)
        double tip = 0, rr = 0;                             // the lowest tip z; the radius squared
        double low = -INFINITY;  // the caller's: how low it can come over the region scanned
        const SweepCutter* cutter = nullptr;
        std::int32_t move = -1;
        bool may_hold(double x, double y, double z) const {
            if (!(z > tip)) return false;
            const double px = x - ax, py = y - ay;
            const double t = std::clamp((px * vx + py * vy) * inv_uu, 0.0, 1.0);
            const double ex = px - t * vx, ey = py - t * vy, ee = ex * ex + ey * ey;
            return ee <= rr && tip + cutter->profile_low(ee) < z;
        }
    };
    MoveReach move_reach(std::int32_t prim) const {
        const Move& m = moves_[std::size_t(prim)];
        const SweepCutter& c = cutters_[m.cutter];
        MoveReach r;
        r.ax = m.a.x;
        r.ay = m.a.y;
        r.vx = m.b.x - m.a.x;
        r.vy = m.b.y - m.a.y;
        const double uu = r.vx * r.vx + r.vy * r.vy;
        r.inv_uu = uu > 1e-24 ? 1 / uu : 0;  // shorter: a plunge (and no overflow)
        r.tip = std::min(m.a.z, m.b.z);
        r.rr = c.radius() * c.radius();
        r.cutter = &c;
        r.move = prim;
        return r;
    }

private:
    struct Move {
        Vec3 a, b;
        std::uint32_t cutter;
    };
    struct CutScratch;
    // Applies the listed moves (all of one cut call: moves [chunk_begin, chunk_end) are
    // being applied) to brick b; sweeps: a ball's, one per move of the chunk, else null.
    void cut_brick(std::size_t b, const std::uint32_t* moves, std::size_t count, std::size_t chunk_begin,
                   std::size_t chunk_end, const BallSweep* sweeps, CutScratch& scratch);
    struct Skip {
        bool pred = false, succ = false;  // the chained previous / next move is applied
        Vec3 a{}, b{};
        double hx = 0, hy = 0;  // the move's direction in xy (general cutters)
    };
    template <class Dist>
    void update_block(Brick& br, const Vec3& corner0, int i0, int j0, int k0, int size, std::uint32_t m,
                      const Dist& dist, const Skip& skip);
    void ball_block(Brick& br, const Vec3& corner0, int i0, int j0, int k0, int size, std::uint32_t m,
                    const BallSweep& ball, double d_centre, double slope, const Skip& skip);
    void fill_air(Brick& br, int i0, int j0, int k0, int size, std::uint32_t m) const;
    void note_air_2(Brick& br, int i0, int j0, int k0) const;
    float largest_need_4(const Brick& br, int i0, int j0, int k0, float* need2) const;
    bool collapse_if_uniform(std::size_t b);
    // removed_volume (volume.cpp)
    void column_moves(int i0, int i1, int j0, int j1, std::vector<std::int32_t>& out) const;
    double lowest_over(const Move& m, double cx, double cy, double radius) const;
    void cut_brick_column(int bi, int bj, const std::int32_t* reach, std::size_t n_reach,
                          std::vector<std::int32_t>& moves, std::vector<double>& tops) const;
    double cut_column(const Move& m, double x, double y, double top) const;
    double sweep_bottom(const Move& m, double x, double y, double zl, double zu, double dl, double du) const;

    Vec3 lo_, hi_, origin_;
    double h_ = 0, band_ = 0;
    int nb_[3] = {0, 0, 0};
    int nc_[3] = {0, 0, 0};
    std::vector<std::unique_ptr<Brick>> bricks_;
    std::vector<std::uint8_t> air_;  // for bricks without storage: 1 air, 0 material
    std::vector<SweepCutter> cutters_;
    std::vector<Move> moves_;
};

// Signed deviation of points from a target surface: the distance to the
// nearest triangle, positive where the point is outside/above the model
// (material left over), negative inside/below it (a gouge). Inside is decided
// by the parity of the model's crossings of a vertical ray going up from the
// point, which also works for open height-field surfaces.
std::vector<double> signed_deviation(const Surface& surface, const double* points, std::size_t n, int threads,
                                     Progress* progress);

}  // namespace intaglio
