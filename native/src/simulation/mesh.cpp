// Contouring the stock's field: dual contouring (with octree simplification)
// and marching cubes, sharing the exact edge crossings.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "simulation/cube_table.hpp"
#include "simulation/stock.hpp"

namespace intaglio {

namespace {

constexpr int B = Stock::kBrick;

double comp(Vec3 v, int axis) { return axis == 0 ? v.x : (axis == 1 ? v.y : v.z); }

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
    Vec3 solve() const {
        double A[3][3] = {{a[0], a[1], a[2]}, {a[1], a[3], a[4]}, {a[2], a[4], a[5]}};
        double V[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
        for (int sweep = 0; sweep < 12; ++sweep) {
            double off = A[0][1] * A[0][1] + A[0][2] * A[0][2] + A[1][2] * A[1][2];
            if (off < 1e-30 * (A[0][0] * A[0][0] + A[1][1] * A[1][1] + A[2][2] * A[2][2]) || off == 0) break;
            for (int p = 0; p < 2; ++p)
                for (int q = p + 1; q < 3; ++q) {
                    if (A[p][q] == 0) continue;
                    double theta = (A[q][q] - A[p][p]) / (2 * A[p][q]);
                    double t = (theta >= 0 ? 1.0 : -1.0) / (std::fabs(theta) + std::sqrt(theta * theta + 1));
                    double cs = 1 / std::sqrt(t * t + 1), sn = t * cs;
                    for (int k = 0; k < 3; ++k) {  // A = J^T A J
                        double akp = A[k][p], akq = A[k][q];
                        A[k][p] = cs * akp - sn * akq;
                        A[k][q] = sn * akp + cs * akq;
                    }
                    for (int k = 0; k < 3; ++k) {
                        double apk = A[p][k], aqk = A[q][k];
                        A[p][k] = cs * apk - sn * aqk;
                        A[q][k] = sn * apk + cs * aqk;
                    }
                    for (int k = 0; k < 3; ++k) {
                        double vkp = V[k][p], vkq = V[k][q];
                        V[k][p] = cs * vkp - sn * vkq;
                        V[k][q] = sn * vkp + cs * vkq;
                    }
                }
        }
        Vec3 mp = mass();
        double r[3] = {b[0] - (a[0] * mp.x + a[1] * mp.y + a[2] * mp.z),
                       b[1] - (a[1] * mp.x + a[3] * mp.y + a[4] * mp.z),
                       b[2] - (a[2] * mp.x + a[4] * mp.y + a[5] * mp.z)};
        double lmax = std::max({std::fabs(A[0][0]), std::fabs(A[1][1]), std::fabs(A[2][2])});
        Vec3 x = mp;
        for (int i = 0; i < 3; ++i) {
            double l = A[i][i];
            if (!(l > 0.01 * lmax) || l <= 0) continue;  // singular values below 0.1 of the largest
            double proj = (V[0][i] * r[0] + V[1][i] * r[1] + V[2][i] * r[2]) / l;
            x = x + Vec3{V[0][i], V[1][i], V[2][i]} * proj;
        }
        return x;
    }
};

struct Cell {
    std::uint16_t local;
    std::uint8_t mask;
    std::int32_t vert[4];
};

// Where a dual contouring vertex may go when its QEF position folds the mesh.
struct VertexHome {
    Vec3 lo, hi;  // its cell (or merged cube)
    Vec3 mass;    // the mean of its crossings
    bool upward;  // all its crossing normals point up (kUpward)
    std::int16_t node = -1;  // merged: its octree node in the brick (level * 512 + index)
    bool single = true;      // its cell holds one sheet (a vertex may move onto the surface)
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

class Contour {
public:
    Contour(const Stock& s, int threads, Progress* progress) : s_(s), threads_(threads), progress_(progress) {
        for (std::size_t b = 0; b < s.brick_total(); ++b)
            if (s.brick(b)) alloc_.push_back(b);
        slot_.assign(s.brick_total(), -1);
        for (std::size_t i = 0; i < alloc_.size(); ++i) slot_[alloc_[i]] = std::int32_t(i);
        edges_.resize(alloc_.size());
        cells_.resize(alloc_.size());
        if (progress_) progress_->set_total(3 * alloc_.size());
    }

    void find_crossings() {
        parallel_for(alloc_.size(), 2, threads_, progress_, [&](std::size_t begin, std::size_t end) {
            for (std::size_t i = begin; i < end; ++i) crossings_of(i);
        });
    }

    SimMesh dual(double simplify) {
        parallel_for(alloc_.size(), 2, threads_, progress_, [&](std::size_t begin, std::size_t end) {
            for (std::size_t i = begin; i < end; ++i) cells_of(i, simplify);
        });
        std::vector<std::uint8_t> fresh(alloc_.size(), 1);
        gather_vertices(fresh);
        std::vector<std::uint8_t> check(alloc_.size(), 1);
        for (int pass = 0;; ++pass) {
            std::vector<std::int32_t> still = unfold(check);
            // A merged vertex that no position unfolds: split its cube and mesh the brick again.
            std::vector<std::size_t> redo;
            for (std::int32_t id : still) {
                const VertexHome& home = homes_[std::size_t(id)];
                if (home.node < 0) continue;
                std::size_t slot = slot_of_vertex(id);
                auto& un = cells_[slot].unmergeable;
                un.insert(std::lower_bound(un.begin(), un.end(), home.node), home.node);
                redo.push_back(slot);
            }
            if (redo.empty() || pass == 8) break;
            std::sort(redo.begin(), redo.end());
            redo.erase(std::unique(redo.begin(), redo.end()), redo.end());
            parallel_for(redo.size(), 1, threads_, nullptr, [&](std::size_t begin, std::size_t end) {
                for (std::size_t r = begin; r < end; ++r) cells_of(redo[r], simplify);
            });
            std::fill(fresh.begin(), fresh.end(), 0);
            for (std::size_t slot : redo) fresh[slot] = 1;
            gather_vertices(fresh);
            std::fill(check.begin(), check.end(), 0);
            for (std::size_t slot : redo) mark_around(slot, check);
        }
        std::vector<VertexHome>().swap(homes_);
        for (BrickCells& c : cells_) std::vector<std::int16_t>().swap(c.unmergeable);
        parallel_for(alloc_.size(), 2, threads_, progress_, [&](std::size_t begin, std::size_t end) {
            for (std::size_t i = begin; i < end; ++i) quads_of(i, cells_[i].tris, nullptr);
        });
        return assemble(verts_, false);
    }

    // The global vertex list: bricks flagged `fresh` bring their new vertices (and
    // give up their own copies), the others keep theirs from the previous list.
    void gather_vertices(const std::vector<std::uint8_t>& fresh) {
        std::vector<std::int32_t> old_off = std::move(voff_);
        std::vector<Vec3> old_verts = std::move(verts_);
        std::vector<VertexHome> old_homes = std::move(homes_);
        voff_.assign(alloc_.size() + 1, 0);
        for (std::size_t i = 0; i < alloc_.size(); ++i) {
            std::int32_t n = fresh[i] ? std::int32_t(cells_[i].verts.size()) : old_off[i + 1] - old_off[i];
            voff_[i + 1] = voff_[i] + n;
        }
        verts_.resize(std::size_t(voff_.back()));
        homes_.resize(verts_.size());
        for (std::size_t i = 0; i < alloc_.size(); ++i) {
            BrickCells& c = cells_[i];
            if (fresh[i]) {
                std::copy(c.verts.begin(), c.verts.end(), verts_.begin() + voff_[i]);
                std::copy(c.homes.begin(), c.homes.end(), homes_.begin() + voff_[i]);
                std::vector<Vec3>().swap(c.verts);
                std::vector<VertexHome>().swap(c.homes);
            } else {
                std::copy(old_verts.begin() + old_off[i], old_verts.begin() + old_off[i + 1], verts_.begin() + voff_[i]);
                std::copy(old_homes.begin() + old_off[i], old_homes.begin() + old_off[i + 1], homes_.begin() + voff_[i]);
            }
        }
    }

    SimMesh marching_cubes() {
        xoff_.assign(alloc_.size() + 1, 0);
        for (std::size_t i = 0; i < alloc_.size(); ++i) xoff_[i + 1] = xoff_[i] + std::int32_t(edges_[i].x.size());
        parallel_for(alloc_.size(), 2, threads_, progress_, [&](std::size_t begin, std::size_t end) {
            for (std::size_t i = begin; i < end; ++i) mc_of(i);
        });
        if (progress_) progress_->advance(alloc_.size());
        std::vector<Vec3> verts(std::size_t(xoff_.back()));
        for (std::size_t i = 0; i < alloc_.size(); ++i)
            for (std::size_t k = 0; k < edges_[i].x.size(); ++k) verts[std::size_t(xoff_[i]) + k] = edges_[i].x[k].p;
        return assemble(verts, true);
    }

private:
    void brick_coords(std::size_t b, int& bi, int& bj, int& bk) const {
        std::size_t nx = std::size_t(s_.bricks_along(0)), ny = std::size_t(s_.bricks_along(1));
        bi = int(b % nx);
        bj = int((b / nx) % ny);
        bk = int(b / (nx * ny));
    }

    const Crossing* crossing(int I, int J, int K, int axis, std::int32_t* global = nullptr) const {
        std::size_t b = s_.brick_index(I >> 3, J >> 3, K >> 3);
        std::int32_t sl = slot_[b];
        if (sl < 0) throw std::logic_error("simulation: sign change next to a brick without values");
        std::uint16_t key = std::uint16_t(Stock::local(I & 7, J & 7, K & 7) * 3 + axis);
        int idx = edges_[std::size_t(sl)].find(key);
        if (idx < 0) throw std::logic_error("simulation: missing edge crossing");
        if (global) *global = xoff_[std::size_t(sl)] + idx;
        return &edges_[std::size_t(sl)].x[std::size_t(idx)];
    }

    Crossing make_crossing(int I, int J, int K, int axis, double f0, double f1) const {
        int d[3] = {0, 0, 0};
        d[axis] = 1;
        Vec3 p0 = s_.corner_position(I, J, K);
        Vec3 dir = Vec3{double(d[0]), double(d[1]), double(d[2])} * s_.resolution();
        // Candidate primitives: the box and the moves that decide the edge's two
        // corners and the corners beside them (a move that shapes the surface between
        // two corners nearly always decides one of these).
        std::int32_t prims[11] = {-1};
        int np = 1;
        auto add_prim = [&](int a, int b, int c) {
            if (a < 0 || b < 0 || c < 0 || a >= s_.corners(0) || b >= s_.corners(1) || c >= s_.corners(2)) return;
            std::int32_t p = s_.prim(a, b, c);
            if (p < 0) return;
            for (int q = 0; q < np; ++q)
                if (prims[q] == p) return;
            prims[np++] = p;
        };
        add_prim(I, J, K);
        add_prim(I + d[0], J + d[1], K + d[2]);
        {
            const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
            for (int end = 0; end < 2; ++end)
                for (int side = 0; side < 4; ++side) {
                    int g3[3] = {I + end * d[0], J + end * d[1], K + end * d[2]};
                    int step = (side & 1) ? 1 : -1;
                    g3[side < 2 ? a1 : a2] += step;
                    add_prim(g3[0], g3[1], g3[2]);
                }
        }
        const int n_base = std::min(np, 3);  // the box and the two corners' own moves come first
        int use = n_base;
        // The field along the edge from the first `use` candidates, and its gradient.
        auto g = [&](double t, Vec3& grad) {
            Vec3 x = p0 + dir * t;
            double best = -INFINITY;
            for (int q = 0; q < use; ++q) {
                Vec3 gq;
                double v = s_.primitive_field(prims[q], x, &gq);
                if (v > best) { best = v; grad = gq; }
            }
            return best;
        };
        const bool m0 = f0 < 0;
        // Newton from the linear estimate (exact for planes), kept inside a bracket
        // [tl, tr] with the material end at tl's side, bisecting when a step leaves it.
        auto solve = [&](double& t, Vec3& n) {
            t = std::clamp(f0 / (f0 - f1), 0.0, 1.0);
            double tl = 0, tr = 1, gt = 0;
            for (int it = 0; it < 40; ++it) {
                gt = g(t, n);
                if (std::fabs(gt) <= 1e-12) return true;
                bool material = gt < 0;
                if (material == m0) tl = t; else tr = t;
                if (tr - tl < 1e-14) return std::isfinite(gt);
                double slope = dot(n, dir);
                double next = slope != 0 ? t - gt / slope : 0.5 * (tl + tr);
                if (!(next > tl && next < tr)) next = 0.5 * (tl + tr);
                t = next;
            }
            return false;
        };
        double t;
        Vec3 n{0, 0, 0};
        bool found = solve(t, n);
        if (np > n_base) {
            // Does a neighbouring corner's move cut deeper at the point found? Then solve on all.
            Vec3 x = p0 + dir * t;
            bool deeper = !found;
            for (int q = n_base; q < np && !deeper; ++q) deeper = s_.primitive_field(prims[q], x, nullptr) > 1e-12;
            if (deeper) {
                use = np;
                found = solve(t, n);
            }
        }
        if (!found) {
            // The candidates do not explain the corners' signs: keep the linear estimate.
            t = std::clamp(f0 / (f0 - f1), 0.0, 1.0);
            g(t, n);
        }
        Crossing c;
        c.p = p0 + dir * t;
        double len = norm(n);
        if (!(len > 0)) {
            n = Vec3{double(d[0]), double(d[1]), double(d[2])} * (m0 ? 1.0 : -1.0);
            len = 1;
        }
        n = n / len;
        c.n[0] = float(n.x); c.n[1] = float(n.y); c.n[2] = float(n.z);
        return c;
    }

    void crossings_of(std::size_t i) {
        std::size_t b = alloc_[i];
        const Stock::Brick* br = s_.brick(b);
        int bi, bj, bk;
        brick_coords(b, bi, bj, bk);
        BrickEdges& out = edges_[i];
        for (int k = 0; k < B; ++k)
            for (int j = 0; j < B; ++j)
                for (int ii = 0; ii < B; ++ii) {
                    int l = Stock::local(ii, j, k);
                    int I = bi * B + ii, J = bj * B + j, K = bk * B + k;
                    double f0 = br->value[l];
                    int loc[3] = {ii, j, k};
                    for (int axis = 0; axis < 3; ++axis) {
                        int g[3] = {I, J, K};
                        g[axis] += 1;
                        if (g[axis] >= s_.corners(axis)) continue;
                        double f1;
                        if (loc[axis] < B - 1) {
                            int nl[3] = {ii, j, k};
                            nl[axis] += 1;
                            f1 = br->value[Stock::local(nl[0], nl[1], nl[2])];
                        } else {
                            f1 = s_.value(g[0], g[1], g[2]);
                        }
                        if ((f0 < 0) == (f1 < 0)) continue;
                        out.key.push_back(std::uint16_t(l * 3 + axis));
                        out.x.push_back(make_crossing(I, J, K, axis, f0, f1));
                    }
                }
    }

    // Material flags of the brick's 9 x 9 x 9 corners (its own and the next bricks' first layer).
    void load_signs(int bi, int bj, int bk, std::uint8_t (&m)[9][9][9]) const {
        const Stock::Brick* br = s_.brick(s_.brick_index(bi, bj, bk));
        for (int k = 0; k < 9; ++k)
            for (int j = 0; j < 9; ++j)
                for (int i = 0; i < 9; ++i) {
                    float v;
                    if (i < 8 && j < 8 && k < 8 && br) {
                        v = br->value[Stock::local(i, j, k)];
                    } else {
                        int I = bi * B + i, J = bj * B + j, K = bk * B + k;
                        if (I >= s_.corners(0) || J >= s_.corners(1) || K >= s_.corners(2)) v = 1.0f;
                        else v = s_.value(I, J, K);
                    }
                    m[k][j][i] = v < 0 ? 1 : 0;
                }
    }
    static int cube_mask(const std::uint8_t (&m)[9][9][9], int i, int j, int k) {
        int mask = 0;
        for (int c = 0; c < 8; ++c) mask |= m[k + (c >> 2)][j + ((c >> 1) & 1)][i + (c & 1)] << c;
        return mask;
    }

    bool in_grid_cell(int I, int J, int K) const {
        return I >= 0 && J >= 0 && K >= 0 && I + 1 < s_.corners(0) && J + 1 < s_.corners(1) && K + 1 < s_.corners(2);
    }

    // Topology safety of merging the cube [G, G + S]^3 into one vertex (Ju et al.):
    // its corner pattern is one unambiguous sheet, and the sign at the middle of
    // every edge, face and of the cube agrees with one of that feature's corners.
    bool safe_to_merge(int I, int J, int K, int S) const {
        if (I + S >= s_.corners(0) || J + S >= s_.corners(1) || K + S >= s_.corners(2)) return false;
        int hs = S / 2;
        bool m[3][3][3];
        for (int z = 0; z < 3; ++z)
            for (int y = 0; y < 3; ++y)
                for (int x = 0; x < 3; ++x) m[z][y][x] = s_.value(I + x * hs, J + y * hs, K + z * hs) < 0;
        int mask = 0;
        for (int c = 0; c < 8; ++c)
            if (m[2 * (c >> 2)][2 * ((c >> 1) & 1)][2 * (c & 1)]) mask |= 1 << c;
        const cube::Pattern& p = cube::pattern(mask);
        if (p.loop_count != 1 || p.ambiguous) return false;
        for (int z = 0; z < 3; ++z)
            for (int y = 0; y < 3; ++y)
                for (int x = 0; x < 3; ++x) {
                    int xs[3] = {x, y, z};
                    bool any_mid = x == 1 || y == 1 || z == 1;
                    if (!any_mid) continue;
                    // corners of the feature: replace each middle coordinate by 0 or 2
                    bool agree = false;
                    for (int c = 0; c < 8 && !agree; ++c) {
                        int q[3];
                        for (int a = 0; a < 3; ++a) q[a] = xs[a] == 1 ? 2 * ((c >> a) & 1) : xs[a];
                        agree = m[q[2]][q[1]][q[0]] == m[z][y][x];
                    }
                    if (!agree) return false;
                }
        return true;
    }

    // The primitives that decide the corners of the cube of S cells at (I, J, K) and of
    // the corners one step outside it along the grid (every corner for a cell; every
    // S/4-th one for a merged cube), with the box: the ones that shape the surface in it.
    static constexpr int kCellPrims = 128;
    int block_prims(int I, int J, int K, int S, std::int32_t* out) const {
        int n = 0;
        out[n++] = -1;
        const int step = std::max(1, S / 4);
        for (int z = -step; z <= S + step; z += step)
            for (int y = -step; y <= S + step; y += step)
                for (int x = -step; x <= S + step; x += step) {
                    int outside = (x < 0 || x > S) + (y < 0 || y > S) + (z < 0 || z > S);
                    if (outside > 1 || n == kCellPrims) continue;
                    int a = I + x, b = J + y, c = K + z;
                    if (a < 0 || b < 0 || c < 0 || a >= s_.corners(0) || b >= s_.corners(1) || c >= s_.corners(2))
                        continue;
                    std::int32_t pr = s_.prim(a, b, c);
                    if (pr < 0) continue;
                    bool seen = false;
                    for (int k = 1; k < n && !seen; ++k) seen = out[k] == pr;
                    if (!seen) out[n++] = pr;
                }
        return n;
    }

    // v moved onto the zero set of the field the primitives give (Newton steps along the
    // gradient, kept in [lo, hi]), as long as each step brings the field closer to zero: a
    // QEF minimiser on a surface curved within the cell sits off it (the tangent planes meet
    // outside a groove), a vertex on a crease (where the field is zero) stays.
    Vec3 onto_surface(Vec3 v, const std::int32_t* prims, int n, Vec3 lo, Vec3 hi, double* residual = nullptr) const {
        auto field = [&](Vec3 x, Vec3& grad) {
            double best = -INFINITY;
            for (int q = 0; q < n; ++q) {
                Vec3 gq;
                double f = s_.primitive_field(prims[q], x, &gq);
                if (f > best) { best = f; grad = gq; }
            }
            return best;
        };
        const double eps = 1e-9 * s_.resolution();
        Vec3 g;
        double f = field(v, g);
        for (int it = 0; it < 4 && std::fabs(f) > eps; ++it) {
            double gg = dot(g, g);
            if (!(gg > 0)) break;
            Vec3 t = v - g * (f / gg);
            t = {std::clamp(t.x, lo.x, hi.x), std::clamp(t.y, lo.y, hi.y), std::clamp(t.z, lo.z, hi.z)};
            Vec3 gt;
            double ft = field(t, gt);
            if (!(std::fabs(ft) < std::fabs(f))) break;
            v = t;
            f = ft;
            g = gt;
        }
        if (residual) *residual = std::fabs(f);
        return v;
    }

    void cells_of(std::size_t i, double simplify) {
        std::size_t b = alloc_[i];
        int bi, bj, bk;
        brick_coords(b, bi, bj, bk);
        const int I0 = bi * B, J0 = bj * B, K0 = bk * B;
        const double h = s_.resolution();
        const Vec3 origin = s_.corner_position(I0, J0, K0);
        BrickCells& out = cells_[i];
        out.cells.clear();
        out.verts.clear();
        out.homes.clear();
        std::uint8_t signs[9][9][9];
        load_signs(bi, bj, bk, signs);
        std::vector<Qef> loop_qef;  // 4 per cell slot
        std::vector<std::int16_t> at(512, -1);
        loop_qef.reserve(256);
        std::vector<Vec3> leaf_pos;
        std::vector<VertexHome> leaf_home;
        for (int k = 0; k < B; ++k)
            for (int j = 0; j < B; ++j)
                for (int ii = 0; ii < B; ++ii) {
                    int I = I0 + ii, J = J0 + j, K = K0 + k;
                    if (!in_grid_cell(I, J, K)) continue;
                    int mask = cube_mask(signs, ii, j, k);
                    if (mask == 0 || mask == 255) continue;
                    const cube::Pattern& p = cube::pattern(mask);
                    Cell c;
                    c.local = std::uint16_t(Stock::local(ii, j, k));
                    c.mask = std::uint8_t(mask);
                    Qef q[4];
                    for (int e = 0; e < 12; ++e) {
                        int lp = p.edge_loop[e];
                        if (lp < 0) continue;
                        int c0 = cube::edge_corner(e, 0);
                        const Crossing* x = crossing(I + (c0 & 1), J + ((c0 >> 1) & 1), K + (c0 >> 2), e >> 2);
                        q[lp].add(x->p - origin, Vec3{x->n[0], x->n[1], x->n[2]});
                    }
                    Vec3 lo = s_.corner_position(I, J, K) - origin;
                    for (int lp = 0; lp < 4; ++lp) {
                        c.vert[lp] = -1;
                        if (lp >= p.loop_count) { q[lp] = Qef{}; continue; }
                        Vec3 v = q[lp].solve();
                        double tol = 0.5 * h;
                        if (!(v.x >= lo.x - tol && v.x <= lo.x + h + tol && v.y >= lo.y - tol && v.y <= lo.y + h + tol &&
                              v.z >= lo.z - tol && v.z <= lo.z + h + tol))
                            v = q[lp].mass();
                        c.vert[lp] = std::int32_t(leaf_pos.size());
                        leaf_pos.push_back(v);
                        leaf_home.push_back({lo + origin, lo + Vec3{h, h, h} + origin, q[lp].mass() + origin,
                                             q[lp].min_nz >= kUpward, -1, p.loop_count == 1});
                    }
                    at[c.local] = std::int16_t(out.cells.size());
                    for (int lp = 0; lp < 4; ++lp) loop_qef.push_back(q[lp]);
                    out.cells.push_back(c);
                }
        // Octree simplification inside the brick: levels 1..3 (2, 4, 8 cells a side).
        // state: 0 no surface, 1 one vertex (mergeable), 2 not mergeable.
        std::vector<std::uint8_t> state[4];
        std::vector<Qef> nq[4];
        std::vector<Vec3> npos[4];
        std::vector<std::int32_t> nvid[4];
        state[0].assign(512, 0);
        nq[0].resize(512);
        for (std::size_t ci = 0; ci < out.cells.size(); ++ci) {
            const Cell& c = out.cells[ci];
            int lc = cube::pattern(c.mask).loop_count;
            state[0][c.local] = lc == 1 ? 1 : 2;
            nq[0][c.local] = loop_qef[4 * ci];
        }
        int top = 0;
        if (simplify > 0) {
            for (int L = 1; L <= 3; ++L) {
                int n = B >> L, nc = B >> (L - 1), S = 1 << L;
                state[L].assign(std::size_t(n * n * n), 0);
                nq[L].resize(std::size_t(n * n * n));
                npos[L].resize(std::size_t(n * n * n));
                bool any = false;
                for (int z = 0; z < n; ++z)
                    for (int y = 0; y < n; ++y)
                        for (int x = 0; x < n; ++x) {
                            int id = (z * n + y) * n + x;
                            bool bad = false, some = false;
                            Qef merged;
                            for (int c = 0; c < 8; ++c) {
                                int cx = 2 * x + (c & 1), cy = 2 * y + ((c >> 1) & 1), cz = 2 * z + (c >> 2);
                                int cid = L == 1 ? Stock::local(cx, cy, cz) : (cz * nc + cy) * nc + cx;
                                std::uint8_t st = state[L - 1][std::size_t(cid)];
                                if (st == 2) bad = true;
                                if (st == 1) { some = true; merged.merge(nq[L - 1][std::size_t(cid)]); }
                            }
                            if (bad) { state[L][std::size_t(id)] = 2; continue; }
                            if (!some) continue;
                            int I = I0 + x * S, J = J0 + y * S, K = K0 + z * S;
                            const auto node = std::int16_t(L * 512 + id);
                            if (std::binary_search(out.unmergeable.begin(), out.unmergeable.end(), node) ||
                                !safe_to_merge(I, J, K, S)) {
                                state[L][std::size_t(id)] = 2;
                                continue;
                            }
                            Vec3 v = merged.solve();
                            Vec3 lo = s_.corner_position(I, J, K) - origin;
                            double ext = S * h, tol = 1e-9 * h;
                            bool inside = v.x >= lo.x - tol && v.x <= lo.x + ext + tol && v.y >= lo.y - tol &&
                                          v.y <= lo.y + ext + tol && v.z >= lo.z - tol && v.z <= lo.z + ext + tol;
                            if (!inside || merged.error(v) > simplify) { state[L][std::size_t(id)] = 2; continue; }
                            state[L][std::size_t(id)] = 1;
                            nq[L][std::size_t(id)] = merged;
                            npos[L][std::size_t(id)] = v;
                            any = true;
                        }
                if (!any) break;
                top = L;
            }
        }
        for (int L = 1; L <= top; ++L) nvid[L].assign(state[L].size(), -1);
        // Emit vertices: a cell uses the coarsest merged node above it, else its own.
        for (Cell& c : out.cells) {
            int lx = c.local & 7, ly = (c.local >> 3) & 7, lz = c.local >> 6;
            int repL = 0, repId = 0;
            for (int L = top; L >= 1; --L) {
                int n = B >> L;
                int id = ((lz >> L) * n + (ly >> L)) * n + (lx >> L);
                if (state[L][std::size_t(id)] == 1) { repL = L; repId = id; break; }
            }
            if (repL > 0) {
                std::int32_t& vid = nvid[repL][std::size_t(repId)];
                if (vid < 0) {
                    vid = std::int32_t(out.verts.size());
                    const int S = 1 << repL, n = B >> repL;
                    int x = repId % n, y = (repId / n) % n, z = repId / (n * n);
                    Vec3 lo = s_.corner_position(I0 + x * S, J0 + y * S, K0 + z * S);
                    std::int32_t prims[kCellPrims];
                    int np = block_prims(I0 + x * S, J0 + y * S, K0 + z * S, S, prims);
                    out.verts.push_back(onto_surface(npos[repL][std::size_t(repId)] + origin, prims, np, lo,
                                                     lo + Vec3{S * h, S * h, S * h}));
                    const Qef& mq = nq[repL][std::size_t(repId)];
                    out.homes.push_back({lo, lo + Vec3{S * h, S * h, S * h}, mq.mass() + origin, mq.min_nz >= kUpward,
                                         std::int16_t(repL * 512 + repId)});
                }
                c.vert[0] = vid;
            } else {
                int lc = cube::pattern(c.mask).loop_count;
                for (int lp = 0; lp < lc; ++lp) {
                    Vec3 v = leaf_pos[std::size_t(c.vert[lp])] + origin;
                    if (lc == 1) {  // onto the surface, where the QEF minimiser may be (half a cell around it)
                        std::int32_t prims[kCellPrims];
                        int np = block_prims(I0 + lx, J0 + ly, K0 + lz, 1, prims);
                        Vec3 lo = s_.corner_position(I0 + lx, J0 + ly, K0 + lz);
                        const Vec3 margin{0.5 * h, 0.5 * h, 0.5 * h};
                        v = onto_surface(v, prims, np, lo - margin, lo + Vec3{h, h, h} + margin);
                    }
                    out.homes.push_back(leaf_home[std::size_t(c.vert[lp])]);
                    c.vert[lp] = std::int32_t(out.verts.size());
                    out.verts.push_back(v);
                }
            }
        }
    }

    const Cell& cell_at(int I, int J, int K, std::int32_t& slot) const {
        std::size_t b = s_.brick_index(I >> 3, J >> 3, K >> 3);
        slot = slot_[b];
        if (slot < 0) throw std::logic_error("simulation: surface cell in a brick without values");
        const Cell* c = cells_[std::size_t(slot)].find(std::uint16_t(Stock::local(I & 7, J & 7, K & 7)));
        if (!c) throw std::logic_error("simulation: missing surface cell");
        return *c;
    }

    // The quad's triangles (0, 1 or 2, into t), the diagonal chosen so that both
    // triangles face the edge's air side (`side` along `axis`): with every vertex
    // in its cell the quad's projection along the edge winds once around it, so
    // one diagonal always does. Else (or for both) the flatter split.
    int triangulate(const std::int32_t q[4], int axis, double side, std::int32_t t[6]) const {
        std::int32_t v[4];
        int n = 0;
        for (int k = 0; k < 4; ++k) {
            if (n > 0 && v[n - 1] == q[k]) continue;
            v[n++] = q[k];
        }
        while (n > 1 && v[n - 1] == v[0]) --n;
        if (n < 3) return 0;
        if (n == 3) {
            std::copy(v, v + 3, t);
            return 1;
        }
        if (v[0] == v[2] || v[1] == v[3]) return 0;
        auto nrm = [&](int a, int b, int c) {
            const std::vector<Vec3>& pos = verts_;
            return cross(pos[std::size_t(v[b])] - pos[std::size_t(v[a])], pos[std::size_t(v[c])] - pos[std::size_t(v[a])]);
        };
        auto agree = [](Vec3 a, Vec3 b) {
            double la = norm(a), lb = norm(b);
            return la > 0 && lb > 0 ? dot(a, b) / (la * lb) : -2.0;
        };
        auto faces_air = [&](int a, int b, int c) { return comp(nrm(a, b, c), axis) * side > 0; };
        bool fa = faces_air(0, 1, 2) && faces_air(0, 2, 3), fb = faces_air(1, 2, 3) && faces_air(1, 3, 0);
        bool first = fa != fb ? fa : agree(nrm(0, 1, 2), nrm(0, 2, 3)) >= agree(nrm(1, 2, 3), nrm(1, 3, 0));
        const int a = first ? 0 : 1;
        const std::int32_t out[6] = {v[a], v[a + 1], v[a + 2], v[a], v[a + 2], v[(a + 3) & 3]};
        std::copy(out, out + 6, t);
        return 2;
    }

    // A triangle folds when it faces the material side of its edge, or faces down
    // where all three vertices belong to a height field (a triangle of zero area,
    // two vertices on one crease, faces neither way).
    bool folds(const std::int32_t* t, int axis, double side) const {
        Vec3 a = verts_[std::size_t(t[0])], b = verts_[std::size_t(t[1])], c = verts_[std::size_t(t[2])];
        Vec3 n = cross(b - a, c - a);
        if (comp(n, axis) * side < 0) return true;
        bool up = homes_[std::size_t(t[0])].upward && homes_[std::size_t(t[1])].upward && homes_[std::size_t(t[2])].upward;
        return up && n.z < -kDown * norm(n);
    }

    // Vertices whose QEF position folds a triangle move into their cell, then (if
    // that is not enough) to their cells' mass point; a few rounds settle it.
    // Returns the vertices of triangles that still fold.
    // Only bricks flagged in `check` are examined; each round then examines the
    // bricks around the vertices it moved.
    std::vector<std::int32_t> unfold(std::vector<std::uint8_t> check) {
        std::vector<std::vector<std::int32_t>> bad(alloc_.size());
        for (int round = 0;; ++round) {
            parallel_for(alloc_.size(), 16, threads_, nullptr, [&](std::size_t begin, std::size_t end) {
                for (std::size_t i = begin; i < end; ++i) {
                    bad[i].clear();
                    if (!check[i]) continue;
                    quads_of(i, cells_[i].tris, &bad[i]);
                    cells_[i].tris.clear();
                }
            });
            std::vector<std::int32_t> move;
            for (const auto& b : bad) move.insert(move.end(), b.begin(), b.end());
            std::sort(move.begin(), move.end());
            move.erase(std::unique(move.begin(), move.end()), move.end());
            if (move.empty() || round == 3) return move;
            std::fill(check.begin(), check.end(), 0);
            const double h = s_.resolution();
            const Vec3 o = s_.corner_position(0, 0, 0);
            for (std::int32_t id : move) {
                Vec3& v = verts_[std::size_t(id)];
                const VertexHome& home = homes_[std::size_t(id)];
                Vec3 target = round == 0 ? v : home.mass;
                v = {std::clamp(target.x, home.lo.x, home.hi.x), std::clamp(target.y, home.lo.y, home.hi.y),
                     std::clamp(target.z, home.lo.z, home.hi.z)};
                if (round < 2 && home.single) {  // onto the surface, in its cell (the last round: the mass point)
                    std::int32_t prims[kCellPrims];
                    int np = block_prims(int(std::lround((home.lo.x - o.x) / h)), int(std::lround((home.lo.y - o.y) / h)),
                                         int(std::lround((home.lo.z - o.z) / h)),
                                         int(std::lround((home.hi.x - home.lo.x) / h)), prims);
                    double fv, fm;
                    v = onto_surface(v, prims, np, home.lo, home.hi, &fv);
                    if (round == 0 && fv > 1e-3 * h) {  // stuck off the surface (a corner of the cell): from the mean?
                        Vec3 m = onto_surface(home.mass, prims, np, home.lo, home.hi, &fm);
                        if (fm < fv) v = m;
                    }
                }
                mark_around(slot_of_vertex(id), check);
            }
        }
    }

    std::size_t slot_of_vertex(std::int32_t id) const {
        return std::size_t(std::upper_bound(voff_.begin(), voff_.end(), id) - voff_.begin()) - 1;
    }

    // Flags brick slot i and its stored neighbours (their quads may use its vertices).
    void mark_around(std::size_t i, std::vector<std::uint8_t>& check) const {
        int bi, bj, bk;
        brick_coords(alloc_[i], bi, bj, bk);
        for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    int x = bi + dx, y = bj + dy, z = bk + dz;
                    if (x < 0 || y < 0 || z < 0 || x >= s_.bricks_along(0) || y >= s_.bricks_along(1) ||
                        z >= s_.bricks_along(2))
                        continue;
                    std::int32_t sl = slot_[s_.brick_index(x, y, z)];
                    if (sl >= 0) check[std::size_t(sl)] = 1;
                }
    }

    // The triangles of brick slot i's quads into tris; with `folded`, also the
    // vertices of triangles that fold.
    void quads_of(std::size_t i, std::vector<std::int32_t>& tris, std::vector<std::int32_t>* folded) const {
        std::size_t b = alloc_[i];
        int bi, bj, bk;
        brick_coords(b, bi, bj, bk);
        const BrickEdges& e = edges_[i];
        static const int off[4][2] = {{-1, -1}, {0, -1}, {0, 0}, {-1, 0}};
        for (std::size_t k = 0; k < e.key.size(); ++k) {
            int l = e.key[k] / 3, axis = e.key[k] % 3;
            int g[3] = {bi * B + (l & 7), bj * B + ((l >> 3) & 7), bk * B + (l >> 6)};
            int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
            std::int32_t q[4];
            for (int r = 0; r < 4; ++r) {
                int c[3] = {g[0], g[1], g[2]};
                c[a1] += off[r][0];
                c[a2] += off[r][1];
                if (!in_grid_cell(c[0], c[1], c[2]))
                    throw std::logic_error("simulation: surface reaches the edge of the grid");
                std::int32_t sl;
                const Cell& cell = cell_at(c[0], c[1], c[2], sl);
                int edge = 4 * axis + (off[r][0] == -1 ? 1 : 0) + 2 * (off[r][1] == -1 ? 1 : 0);
                int lp = cube::pattern(cell.mask).edge_loop[edge];
                if (lp < 0) throw std::logic_error("simulation: cell without the shared crossing");
                q[r] = voff_[std::size_t(sl)] + cell.vert[lp];
            }
            bool material_low = s_.value(g[0], g[1], g[2]) < 0;
            if (!material_low) {
                std::swap(q[0], q[3]);
                std::swap(q[1], q[2]);
            }
            const double side = material_low ? 1.0 : -1.0;
            std::int32_t t[6];
            int nt = triangulate(q, axis, side, t);
            tris.insert(tris.end(), t, t + 3 * nt);
            if (folded)
                for (int k = 0; k < nt; ++k)
                    if (folds(t + 3 * k, axis, side)) folded->insert(folded->end(), t + 3 * k, t + 3 * k + 3);
        }
    }

    void mc_of(std::size_t i) {
        std::size_t b = alloc_[i];
        int bi, bj, bk;
        brick_coords(b, bi, bj, bk);
        BrickCells& out = cells_[i];
        std::uint8_t signs[9][9][9];
        load_signs(bi, bj, bk, signs);
        for (int k = 0; k < B; ++k)
            for (int j = 0; j < B; ++j)
                for (int ii = 0; ii < B; ++ii) {
                    int I = bi * B + ii, J = bj * B + j, K = bk * B + k;
                    if (!in_grid_cell(I, J, K)) continue;
                    int mask = cube_mask(signs, ii, j, k);
                    if (mask == 0 || mask == 255) continue;
                    const cube::Pattern& p = cube::pattern(mask);
                    for (int lp = 0; lp < p.loop_count; ++lp) {
                        int n = p.loop_size[lp];
                        std::int32_t ids[12];
                        Vec3 centre{0, 0, 0};
                        for (int q = 0; q < n; ++q) {
                            int e = p.loop_edges[lp][q];
                            int c0 = cube::edge_corner(e, 0);
                            const Crossing* x = crossing(I + (c0 & 1), J + ((c0 >> 1) & 1), K + (c0 >> 2), e >> 2, &ids[q]);
                            centre = centre + x->p;
                        }
                        int apex = p.loop_apex[lp];
                        if (apex >= 0) {
                            for (int q = 1; q + 1 < n; ++q)
                                out.tris.insert(out.tris.end(),
                                                {ids[apex], ids[(apex + q) % n], ids[(apex + q + 1) % n]});
                        } else {
                            // No fan stays inside the cube: fan around the loop's centre (encoded negative).
                            std::int32_t cid = -1 - std::int32_t(out.extra.size());
                            out.extra.push_back(centre / double(n));
                            for (int q = 0; q < n; ++q) out.tris.insert(out.tris.end(), {cid, ids[q], ids[(q + 1) % n]});
                        }
                    }
                }
    }

    SimMesh assemble(std::vector<Vec3>& verts, bool with_extra) {
        if (with_extra) {
            for (std::size_t i = 0; i < alloc_.size(); ++i) {
                std::int32_t base = std::int32_t(verts.size());
                verts.insert(verts.end(), cells_[i].extra.begin(), cells_[i].extra.end());
                for (std::int32_t& t : cells_[i].tris)
                    if (t < 0) t = base + (-1 - t);
            }
        }
        std::size_t nt = 0;
        for (const auto& c : cells_) nt += c.tris.size();
        std::vector<std::int32_t> remap(verts.size(), -1);
        SimMesh out;
        out.triangles.reserve(nt);
        std::int32_t used = 0;
        for (const auto& c : cells_)
            for (std::int32_t t : c.tris) {
                std::int32_t& r = remap[std::size_t(t)];
                if (r < 0) r = used++;
                out.triangles.push_back(r);
            }
        out.vertices.resize(3 * std::size_t(used));
        for (std::size_t v = 0; v < verts.size(); ++v) {
            std::int32_t r = remap[v];
            if (r < 0) continue;
            out.vertices[3 * std::size_t(r)] = verts[v].x;
            out.vertices[3 * std::size_t(r) + 1] = verts[v].y;
            out.vertices[3 * std::size_t(r) + 2] = verts[v].z;
        }
        return out;
    }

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
};

}  // namespace

SimMesh Stock::mesh_dual(double simplify, int threads, Progress* progress) const {
    if (!std::isfinite(simplify) || simplify < 0)
        throw InputError("simplify must be a non-negative QEF error in mm^2");
    Contour c(*this, threads, progress);
    c.find_crossings();
    return c.dual(simplify);
}

SimMesh Stock::mesh_marching_cubes(int threads, Progress* progress) const {
    Contour c(*this, threads, progress);
    c.find_crossings();
    return c.marching_cubes();
}

}  // namespace intaglio
