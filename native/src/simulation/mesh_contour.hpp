// Private to the stock's contouring (mesh.cpp, mesh_vertices.cpp, mesh_folds.cpp): the
// exact crossings of the field's sign changes on the grid edges, the cells' surface
// components (cube_table.hpp; an ambiguous face resolved once by the field at its centre,
// so both cells sharing it agree), their dual contouring vertices with the octree
// simplification, and the fold repair that keeps every face facing the air side of its edge.
//
// The contract of the two meshes (Stock::mesh_dual, Stock::mesh_marching_cubes) is in
// stock.hpp. Numerical limits: a crossing is solved by Newton steps to |field| <= 1e-12
// (else the linear estimate stays); a cell's vertex stays within half a cell of the cell
// (else its crossings' mass point), a merged cube's within the cube and under the
// `simplify` QEF error (one of a cell's several sheets' vertices within the box of its
// crossings); a vertex moves onto the surface only while that brings the field
// closer to zero (to kSurface = 1e-9 of a cell), from its crossings' mean instead where
// that ends nearer and the first try stayed kStuck = 1e-3 of a cell off, and on the field
// of more moves where a move that can reach the vertex's brick (Stock::moves_by_column,
// grown by a cell) cuts deeper at the point found (a move that decides no corner; up to
// kReachRounds = 3 times); a merged vertex left more than kStuck = 1e-3 of a cell off
// that surface (placed, or moved by the fold repair) has its cube split, as has one that
// still folds or shares a triangle with a cell's vertex that does; the fold repair moves
// vertices in at most 9 rounds per pass (2 placing, 3 leaning a downward face up to
// vertical, 4 aligning stacked cells' xy; the leaning and aligning in the serial order of the
// folding triangles) and runs 9 passes of splitting merged cubes (a merged vertex still
// folding or off the surface after the last pass stays). Everything is per brick (the
// final numbering of the vertices, by their first use in the triangles, is found in
// parallel but is that of the serial scan), so the result is the same at any thread count.
// The contouring keeps a copy of each ball move's sweep set up (about 100 bytes a move)
// and the list of moves reaching each brick column (8 bytes per move and column reached)
// besides the crossings and cells.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <vector>

#include "simulation/cube_table.hpp"
#include "simulation/stock.hpp"

namespace intaglio::contour {

constexpr int B = Stock::kBrick;

inline double comp(Vec3 v, int axis) { return axis == 0 ? v.x : (axis == 1 ? v.y : v.z); }

// Crossing normals no further below the horizontal than this make a cell part
// of a height field (every 3-axis cut surface, its vertical walls included:
// the flat cutter's side, the stock's sides), where no face of the mesh may face
// downward: tilt below the vertical by more than kDown (rounding on a vertical wall).
constexpr double kUpward = -1e-6;
constexpr double kDown = 1e-6;

struct Crossing {
    Vec3 p;
    float n[3];
};

// The sign-changing grid edges whose low corner lies in one brick, sorted by key.
struct BrickEdges {
    std::vector<std::uint16_t> key;  // local corner * 3 + axis
    std::vector<Crossing> x;
    int find(std::uint16_t k) const {
        auto it = std::lower_bound(key.begin(), key.end(), k);
        if (it == key.end() || *it != k) return -1;
        return int(it - key.begin());
    }
};

// Quadratic error function: sum over planes (n, p) of (n . (x - p))^2, in
// coordinates relative to a brick origin.
struct Qef {
    double a[6] = {0, 0, 0, 0, 0, 0};  // xx xy xz yy yz zz
    double b[3] = {0, 0, 0};
    double c = 0;
    double m[3] = {0, 0, 0};
    double min_nz = 1;  // lowest z component of the normals
    int count = 0;
    void add(Vec3 p, Vec3 n) {
        min_nz = std::min(min_nz, n.z);
        double d = dot(n, p);
        a[0] += n.x * n.x; a[1] += n.x * n.y; a[2] += n.x * n.z;
        a[3] += n.y * n.y; a[4] += n.y * n.z; a[5] += n.z * n.z;
        b[0] += n.x * d; b[1] += n.y * d; b[2] += n.z * d;
        c += d * d;
        m[0] += p.x; m[1] += p.y; m[2] += p.z;
        ++count;
    }
    void merge(const Qef& o) {
        for (int i = 0; i < 6; ++i) a[i] += o.a[i];
        for (int i = 0; i < 3; ++i) { b[i] += o.b[i]; m[i] += o.m[i]; }
        c += o.c;
        min_nz = std::min(min_nz, o.min_nz);
        count += o.count;
    }
    Vec3 mass() const { return count ? Vec3{m[0], m[1], m[2]} / double(count) : Vec3{}; }
    double error(Vec3 x) const {
        double ax = a[0] * x.x + a[1] * x.y + a[2] * x.z;
        double ay = a[1] * x.x + a[3] * x.y + a[4] * x.z;
        double az = a[2] * x.x + a[4] * x.y + a[5] * x.z;
        double e = x.x * ax + x.y * ay + x.z * az - 2 * (x.x * b[0] + x.y * b[1] + x.z * b[2]) + c;
        return std::max(e, 0.0);
    }
    // Minimiser nearest the mass point: truncated pseudo-inverse of the
    // symmetric 3x3 normal matrix from its eigen-decomposition (Jacobi).
    Vec3 solve() const;
};

struct Cell {
    std::uint16_t local;
    std::uint16_t pattern;  // cube::pattern_index of its corner signs and joined faces
    std::int32_t vert[4];
};

// Where a dual contouring vertex may go when its QEF position folds the mesh.
struct VertexHome {
    Vec3 lo, hi;  // its cell (or merged cube)
    Vec3 mass;    // the mean of its crossings
    bool upward;  // all its crossing normals point up (kUpward)
    std::int16_t node = -1;  // merged: its octree node in the brick (level * 512 + index)
    bool single = true;      // its cell holds one sheet (the fold repair may move it onto the surface)
};

struct BrickCells {
    std::vector<Cell> cells;  // sorted by local
    std::vector<Vec3> verts;  // dual contouring vertices of this brick (absolute)
    std::vector<VertexHome> homes;  // one per vertex
    std::vector<std::int16_t> unmergeable;  // octree nodes whose merged vertex folded (sorted)
    std::vector<std::int32_t> tris;
    std::vector<Vec3> extra;  // marching cubes: loop centres
    const Cell* find(std::uint16_t l) const {
        auto it = std::lower_bound(cells.begin(), cells.end(), l,
                                   [](const Cell& c, std::uint16_t v) { return c.local < v; });
        if (it == cells.end() || it->local != l) return nullptr;
        return &*it;
    }
};

// One contouring of one stock: crossings first (find_crossings), then either mesh.
class Contour {
public:
    Contour(const Stock& s, int threads, Progress* progress) : s_(s), threads_(threads), progress_(progress) {
        for (std::size_t b = 0; b < s.brick_total(); ++b)
            if (s.brick(b)) alloc_.push_back(b);
        slot_.assign(s.brick_total(), -1);
        for (std::size_t i = 0; i < alloc_.size(); ++i) slot_[alloc_[i]] = std::int32_t(i);
        edges_.resize(alloc_.size());
        cells_.resize(alloc_.size());
        balls_.resize(s.move_count());
        is_ball_.resize(s.move_count());
        parallel_for(s.move_count(), 4096, threads, nullptr, [&](std::size_t begin, std::size_t end) {
            for (std::size_t m = begin; m < end; ++m)
                if ((is_ball_[m] = s.is_ball_move(std::int32_t(m)))) balls_[m] = s.ball_move_sweep(std::int32_t(m));
        });
        if (progress_) progress_->set_total(3 * alloc_.size());
    }

    void find_crossings();
    SimMesh dual(double simplify);

    // The global vertex list: bricks flagged `fresh` bring their new vertices (and
    // give up their own copies), the others keep theirs from the previous list.
    void gather_vertices(const std::vector<std::uint8_t>& fresh);
    SimMesh marching_cubes();

private:
    // Stock::primitive_field, a ball's move through its sweep set up once (the same bits).
    double field(std::int32_t prim, Vec3 p, Vec3* grad) const {
        if (prim >= 0 && is_ball_[std::size_t(prim)]) {
            double d = balls_[std::size_t(prim)](p, grad);
            if (grad) *grad = -*grad;
            return -d;
        }
        return s_.primitive_field(prim, p, grad);
    }
    void brick_coords(std::size_t b, int& bi, int& bj, int& bk) const;
    const Crossing* crossing(int I, int J, int K, int axis, std::int32_t* global = nullptr) const;
    Crossing make_crossing(int I, int J, int K, int axis, double f0, double f1) const;
    void crossings_of(std::size_t i);

    // Material flags of the brick's 9 x 9 x 9 corners (its own and the next bricks' first layer).
    void load_signs(int bi, int bj, int bk, std::uint8_t (&m)[9][9][9]) const;
    static int cube_mask(const std::uint8_t (&m)[9][9][9], int i, int j, int k);
    // The ambiguous faces (cube::ambiguous_faces) of the cell at (I, J, K) with corner signs
    // `mask` that join its material corners (face_joins), as cube::pattern_index takes them.
    int joined_faces(int I, int J, int K, int mask) const;
    // Whether the material joins across the face of the grid with low corner (I, J, K) normal
    // to `axis`: the field at its centre is material, from the box, the primitives of the
    // corners of the two cells sharing it and the moves before and after those (a move
    // that cuts between corners is often its pass's neighbour of one that decides a corner):
    // the same answer from either cell.
    bool face_joins(int I, int J, int K, int axis) const;
    bool in_grid_cell(int I, int J, int K) const;

    // Topology safety of merging the cube [G, G + S]^3 into one vertex (Ju et al.):
    // its corner pattern is one unambiguous sheet, and the sign at the middle of
    // every edge, face and of the cube agrees with one of that feature's corners.
    bool safe_to_merge(int I, int J, int K, int S) const;

public:
    static constexpr int kCellPrims = 128;

private:

    // The primitives that decide the corners of the cube of S cells at (I, J, K) and of
    // the corners one step outside it along the grid (every corner for a cell; every
    // S/4-th one for a merged cube), with the box: the ones that shape the surface in it.
    int block_prims(int I, int J, int K, int S, std::int32_t* out) const;
    // The same from a brick's copy of the primitives of its corners and the two
    // layers around it (all that block_prims reaches from a cell or cube of it).
    struct PrimHalo {
        static constexpr int kLow = 2, kSide = B + 5;  // brick-local corners -2 .. 10
        int I0 = 0, J0 = 0, K0 = 0;                   // the grid corner of prim[0]
        std::int32_t prim[kSide * kSide * kSide];     // -2: none, or outside the grid
    };
    void load_prims(int bi, int bj, int bk, PrimHalo& halo) const;
    int block_prims(const PrimHalo& halo, int I, int J, int K, int S, std::int32_t* out) const;

    // v moved onto the zero set of the field the primitives give (Newton steps along the
    // gradient, kept in [lo, hi]), as long as each step brings the field closer to zero: a
    // QEF minimiser on a surface curved within the cell sits off it (the tangent planes meet
    // outside a groove), a vertex on a crease (where the field is zero) stays.
    Vec3 onto_surface(Vec3 v, const std::int32_t* prims, int n, Vec3 lo, Vec3 hi, double* residual = nullptr) const;
    // onto_surface from v; where that stays off the surface by more than kStuck cells (the
    // steps left [lo, hi], as from a QEF minimiser far along tangent planes that meet away
    // from a curved surface) and `from_mass`, from `mass` (its crossings' mean) instead if
    // that gets nearer. Then, while moves of `reach` (reach_over the vertex's home) cut
    // deeper at the point found, again with those moves too (at most kReachRounds times):
    // a pass that decides no corner near the vertex (a ball pass shaving the crest between
    // two others whose sweeps hold the corners around it) still shapes it.
    static constexpr double kSurface = 1e-9;  // cells: |field| on the surface
    static constexpr int kReachRounds = 3;
    // prims (n of them) into out, then the moves before and after each on its pass not
    // among them (at most 3 n in all).
    int with_chained(const std::int32_t* prims, int n, std::int32_t* out) const;
    static constexpr double kStuck = 1e-3;    // cells
    Vec3 onto_surface_from(Vec3 v, Vec3 mass, const std::int32_t* prims, int n, Vec3 lo, Vec3 hi,
                           std::span<const Stock::MoveReach> reach, double* residual = nullptr,
                           bool from_mass = true) const;
    // The moves reaching each brick column (reach_start_, reach_) with how low each can come
    // over the column grown by half a cell (reach_low_, Stock::lowest_over rounded down to
    // float), lowest first (then by move): a point's scan ends at the first that cannot reach
    // down to it.
    void index_reach();
    // The moves of brick column (bi, bj) that may cut a point of it below `top`, in that
    // order, each with its reach_low_ as MoveReach::low.
    void column_reach(int bi, int bj, double top, std::vector<Stock::MoveReach>& out) const;
    // The same for the box [lo, hi] inside one brick column (a vertex's home), by its own xy.
    void reach_over(Vec3 lo, Vec3 hi, std::vector<Stock::MoveReach>& out) const;
    // The field at p of prims and of the moves of reach that may hold p (the field
    // onto_surface_from places a vertex on).
    double field_with_reach(Vec3 p, const std::int32_t* prims, int n, std::span<const Stock::MoveReach> reach) const;
    void cells_of(std::size_t i, double simplify);
    const Cell& cell_at(int I, int J, int K, std::int32_t& slot) const;

    // The quad's triangles (0, 1 or 2, into t), the diagonal chosen so that both
    // triangles face the edge's air side (`side` along `axis`): with every vertex
    // in its cell the quad's projection along the edge winds once around it, so
    // one diagonal always does. Else (or for both) the flatter split.
    int triangulate(const std::int32_t q[4], int axis, double side, std::int32_t t[6]) const;

    // A triangle folds when it faces the material side of its edge, or faces down
    // where all three vertices belong to a height field (a triangle of zero area,
    // two vertices on one crease, faces neither way).
    bool folds(const std::int32_t* t, int axis, double side) const;

    // Vertices whose QEF position folds a triangle move into their cell and onto the
    // surface, then (if that is not enough) from their cells' mass point onto the surface
    // (kPlaceRounds); then the triangles that still face down lean up to vertical (lean_up,
    // kLeanRounds), and last the cells one above the other in a folding triangle take their
    // mean xy (align_stacks, kAlignRounds). Returns the vertices of triangles that still fold
    // and the merged vertices it moved that end off the surface by more than kStuck (the
    // caller splits those vertices' cubes). Only bricks flagged in `check` are examined;
    // each round then examines the bricks around the vertices of folding triangles.
    std::vector<std::int32_t> unfold(std::vector<std::uint8_t> check);
    static constexpr int kPlaceRounds = 2, kLeanRounds = 3, kAlignRounds = 4;
    // Vertex id at `target` kept in its home, then (a one-sheet home) onto the surface there,
    // from its crossings' mean too where `from_mass` and that gets nearer (onto_surface_from).
    void into_home(std::int32_t id, Vec3 target, bool from_mass, std::vector<Stock::MoveReach>& reach);
    // The field a vertex of `home` is placed on: its primitives (into prims; returns their
    // count) and the moves reaching it (reach_over).
    int home_field(const VertexHome& home, std::int32_t* prims, std::vector<Stock::MoveReach>& reach) const;
    // The folding triangles' (three ids each) cells' vertices that lie outside their cells (a
    // first placement may be half a cell out) move in and onto the surface there (into_home,
    // as in the first round): with every vertex in its cell a quad's projection along its edge winds
    // round it, so one of its diagonals faces the air side.
    void into_cells(const std::vector<std::int32_t>& folding, std::vector<std::uint8_t>& check);
    // Each folding triangle over a height field that faces down: its cells' vertices move in
    // xy, each within its cell, by the least moves (by the sum of their squares, to first
    // order) that turn it vertical, then up or down onto the surface where it crosses the cell
    // over the new xy (onto_surface_vertically). A face's tilt does not depend on the heights,
    // so that keeps what the move gained. Under a wall of 70 to 85 degrees, whose vertices
    // sit on the surface at xy a little off each other, the moves are small; a merged vertex
    // is not moved (its cube is split if the triangle still folds).
    void lean_up(const std::vector<std::int32_t>& folding, std::vector<std::uint8_t>& check);
    // v (of vertex id, a cell's) at the height in its cell where the field is zero over v's xy
    // (bisection to kSurface of a cell: the field rises with z over a height field); v as it
    // is where the surface does not cross the cell there or the cell holds several sheets.
    Vec3 onto_surface_vertically(std::int32_t id, Vec3 v) const;
    // Whether vertices a and b belong to cells one above the other (not merged cubes).
    bool stacked_cells(std::int32_t a, std::int32_t b) const;
    // The last resort: each folding triangle of a quad round a horizontal edge (two columns
    // and two layers of cells) holds two vertices of one cell column; such pairs (of triangles
    // without a merged vertex: splitting its cube costs no accuracy), joined into
    // stacks (`stacked` keeps them from round to round), take their mean xy (each then moved
    // onto the surface vertically where it crosses its cell there). A triangle with
    // an aligned pair is exactly vertical, and every vertex stays in its cell, so a quad round
    // a vertical edge still winds round it. It costs the vertices their place on the surface
    // (a wall of 85 degrees over a stack of three cells: up to 0.13 of a cell, less where the
    // vertical move finds the surface in the cell), so it is only for
    // what leaning does not unfold (the walls of a ridge thinner than a cell, whose vertices
    // lie on its two flanks).
    void align_stacks(const std::vector<std::int32_t>& folding,
                      std::vector<std::pair<std::int32_t, std::int32_t>>& stacked, std::vector<std::uint8_t>& check);
    std::size_t slot_of_vertex(std::int32_t id) const;

    // Flags brick slot i and its stored neighbours (their quads may use its vertices).
    void mark_around(std::size_t i, std::vector<std::uint8_t>& check) const;

    // The triangles of brick slot i's quads into tris; with `folded`, also the
    // vertices of triangles that fold.
    void quads_of(std::size_t i, std::vector<std::int32_t>& tris, std::vector<std::int32_t>* folded) const;
    void mc_of(std::size_t i);
    SimMesh assemble(std::vector<Vec3>& verts, bool with_extra);

    const Stock& s_;
    int threads_;
    Progress* progress_;
    std::vector<std::size_t> alloc_;
    std::vector<std::int32_t> slot_;
    std::vector<BrickEdges> edges_;
    std::vector<BrickCells> cells_;
    std::vector<std::int32_t> voff_, xoff_;
    std::vector<Vec3> verts_;
    std::vector<VertexHome> homes_;
    // Per brick: its triangles (tris) were made from the current vertices and numbers.
    std::vector<std::uint8_t> tris_current_;
    // dual: Stock::moves_by_column with a cell's margin (the moves reaching each brick column)
    std::vector<std::uint32_t> reach_start_;
    std::vector<std::int32_t> reach_;
    std::vector<float> reach_low_;
    std::vector<BallSweep> balls_;       // per move: a ball's sweep (is_ball_), else unused
    std::vector<std::uint8_t> is_ball_;
};

}  // namespace intaglio::contour
