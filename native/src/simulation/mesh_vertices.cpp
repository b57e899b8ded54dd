// Dual contouring vertices: each cell's QEF minimiser (moved onto the surface where
// the cell holds one sheet) and the octree simplification that merges cubes of cells
// whose QEF error stays under `simplify` and whose topology allows it.
#include "simulation/mesh_contour.hpp"

#include <array>

namespace intaglio::contour {

Vec3 Qef::solve() const {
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

bool Contour::safe_to_merge(int I, int J, int K, int S) const {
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

namespace {

// The primitives in out (the box first), each once, in the order first met;
// prim_at(I, J, K) gives a corner's (negative: none, or outside the grid).
template <class PrimAt>
int collect_block_prims(const PrimAt& prim_at, int I, int J, int K, int S, std::int32_t* out) {
    int n = 0;
    out[n++] = -1;
    const int step = std::max(1, S / 4);
    for (int z = -step; z <= S + step; z += step)
        for (int y = -step; y <= S + step; y += step)
            for (int x = -step; x <= S + step; x += step) {
                int outside = (x < 0 || x > S) + (y < 0 || y > S) + (z < 0 || z > S);
                if (outside > 1 || n == Contour::kCellPrims) continue;
                std::int32_t pr = prim_at(I + x, J + y, K + z);
                if (pr < 0 || out[n - 1] == pr) continue;  // neighbours mostly share theirs
                bool seen = false;
                for (int k = 1; k < n && !seen; ++k) seen = out[k] == pr;
                if (!seen) out[n++] = pr;
            }
    return n;
}

}  // namespace

int Contour::block_prims(int I, int J, int K, int S, std::int32_t* out) const {
    auto prim_at = [&](int a, int b, int c) {
        if (a < 0 || b < 0 || c < 0 || a >= s_.corners(0) || b >= s_.corners(1) || c >= s_.corners(2)) return -2;
        return int(s_.prim(a, b, c));
    };
    return collect_block_prims(prim_at, I, J, K, S, out);
}

void Contour::load_prims(int bi, int bj, int bk, PrimHalo& halo) const {
    constexpr int W = PrimHalo::kSide, L = PrimHalo::kLow;
    halo.I0 = bi * B - L;
    halo.J0 = bj * B - L;
    halo.K0 = bk * B - L;
    for (int z = 0; z < W; ++z)
        for (int y = 0; y < W; ++y) {
            std::int32_t* row = halo.prim + (z * W + y) * W;
            const int J = halo.J0 + y, K = halo.K0 + z;
            if (J < 0 || K < 0 || J >= s_.corners(1) || K >= s_.corners(2)) {
                std::fill(row, row + W, -2);
                continue;
            }
            for (int x = 0; x < W;) {  // runs of the row inside one brick
                const int I = halo.I0 + x;
                const int run = I < 0 ? -I : std::min(W - x, B - (I & 7));
                const Stock::Brick* br =
                    I < 0 || I >= s_.corners(0) ? nullptr : s_.brick(s_.brick_index(I >> 3, J >> 3, K >> 3));
                if (!br) std::fill(row + x, row + x + run, -2);
                else std::copy_n(br->prim + Stock::local(I & 7, J & 7, K & 7), run, row + x);
                x += run;
            }
        }
}

int Contour::block_prims(const PrimHalo& halo, int I, int J, int K, int S, std::int32_t* out) const {
    constexpr int W = PrimHalo::kSide;
    const std::int32_t* at = halo.prim + ((K - halo.K0) * W + (J - halo.J0)) * W + (I - halo.I0);
    if (S > 1) return collect_block_prims([&](int a, int b, int c) { return int(at[((c - K) * W + (b - J)) * W + (a - I)]); },
                                          I, J, K, S, out);
    // A cell (the most common call): the same corners in the same order, from a table of their offsets.
    struct Offsets {
        int n = 0, at[64];
        Offsets() {
            for (int z = -1; z <= 2; ++z)
                for (int y = -1; y <= 2; ++y)
                    for (int x = -1; x <= 2; ++x)
                        if ((x < 0 || x > 1) + (y < 0 || y > 1) + (z < 0 || z > 1) <= 1) at[n++] = (z * W + y) * W + x;
        }
    };
    static const Offsets cell;
    int n = 0;
    out[n++] = -1;
    for (int q = 0; q < cell.n; ++q) {  // fewer than kCellPrims corners
        std::int32_t pr = at[cell.at[q]];
        if (pr < 0 || out[n - 1] == pr) continue;
        bool seen = false;
        for (int k = 1; k < n && !seen; ++k) seen = out[k] == pr;
        if (!seen) out[n++] = pr;
    }
    return n;
}

Vec3 Contour::onto_surface(Vec3 v, const std::int32_t* prims, int n, Vec3 lo, Vec3 hi, double* residual) const {
    auto field_at = [&](Vec3 x, Vec3& grad) {
        double best = -INFINITY;
        for (int q = 0; q < n; ++q) {
            Vec3 gq;
            double f = field(prims[q], x, &gq);
            if (f > best) { best = f; grad = gq; }
        }
        return best;
    };
    const double eps = kSurface * s_.resolution();
    Vec3 g;
    double f = field_at(v, g);
    for (int it = 0; it < 4 && std::fabs(f) > eps; ++it) {
        double gg = dot(g, g);
        if (!(gg > 0)) break;
        Vec3 t = v - g * (f / gg);
        t = {std::clamp(t.x, lo.x, hi.x), std::clamp(t.y, lo.y, hi.y), std::clamp(t.z, lo.z, hi.z)};
        Vec3 gt;
        double ft = field_at(t, gt);
        if (!(std::fabs(ft) < std::fabs(f))) break;
        v = t;
        f = ft;
        g = gt;
    }
    if (residual) *residual = std::fabs(f);
    return v;
}

int Contour::with_chained(const std::int32_t* prims, int n, std::int32_t* out) const {
    std::copy(prims, prims + n, out);
    int m = n;
    const auto moves = std::int32_t(s_.move_count());
    for (int q = 0; q < n; ++q) {
        if (prims[q] < 0) continue;
        for (std::int32_t c : {prims[q] - 1, prims[q] + 1})
            if (c >= 0 && c < moves && std::find(out, out + m, c) == out + m) out[m++] = c;
    }
    return m;
}

Vec3 Contour::onto_surface_from(Vec3 v, Vec3 mass, const std::int32_t* prims, int n, Vec3 lo, Vec3 hi,
                                std::span<const Stock::MoveReach> reach, double* residual, bool from_mass) const {
    const double h = s_.resolution();
    auto place = [&](const std::int32_t* p, int np, double& f) {
        Vec3 r = onto_surface(v, p, np, lo, hi, &f);
        if (from_mass && f > kStuck * h) {
            double fm;
            Vec3 m = onto_surface(mass, p, np, lo, hi, &fm);
            if (fm < f) {
                r = m;
                f = fm;
            }
        }
        return r;
    };
    double f;
    Vec3 r = place(prims, n, f);
    std::vector<std::int32_t> all;  // prims and the moves of reach found cutting deeper
    for (int round = 0; round < kReachRounds; ++round) {
        const std::size_t before = all.size();
        for (const Stock::MoveReach& m : reach) {
            if (m.low >= r.z) break;
            if (!m.may_hold(r.x, r.y, r.z) || field(m.move, r, nullptr) <= kSurface * h) continue;
            if (all.empty()) all.assign(prims, prims + n);
            if (std::find(all.begin(), all.end(), m.move) == all.end()) all.push_back(m.move);
        }
        if (all.size() == before) break;
        r = place(all.data(), int(all.size()), f);
    }
    if (residual) *residual = f;
    return r;
}

void Contour::index_reach() {
    const double h = s_.resolution(), span = B * h;
    s_.moves_by_column(reach_start_, reach_, h);
    reach_low_.resize(reach_.size());
    const int nx = s_.bricks_along(0);
    const Vec3 o = s_.corner_position(0, 0, 0);
    const std::size_t columns = reach_start_.size() - 1;
    parallel_for(columns, 64, threads_, nullptr, [&](std::size_t begin, std::size_t end) {
        std::vector<std::pair<float, std::int32_t>> order;
        for (std::size_t c = begin; c < end; ++c) {
            const std::uint32_t k0 = reach_start_[c], k1 = reach_start_[c + 1];
            const double cx = o.x + (double(c % std::size_t(nx)) + 0.5) * span;
            const double cy = o.y + (double(c / std::size_t(nx)) + 0.5) * span;
            const double radius = 0.7071067811865476 * (span + h);
            order.clear();
            for (std::uint32_t k = k0; k < k1; ++k) {
                const double low = s_.lowest_over(reach_[k], cx, cy, radius);
                float f = float(low);
                if (double(f) > low) f = std::nextafter(f, -INFINITY);
                order.emplace_back(f, reach_[k]);
            }
            std::sort(order.begin(), order.end());
            for (std::uint32_t k = k0; k < k1; ++k) {
                reach_low_[k] = order[k - k0].first;
                reach_[k] = order[k - k0].second;
            }
        }
    });
}

void Contour::column_reach(int bi, int bj, double top, std::vector<Stock::MoveReach>& out) const {
    out.clear();
    const std::size_t c = std::size_t(bj) * std::size_t(s_.bricks_along(0)) + std::size_t(bi);
    for (std::uint32_t k = reach_start_[c]; k < reach_start_[c + 1] && double(reach_low_[k]) < top; ++k) {
        out.push_back(s_.move_reach(reach_[k]));
        out.back().low = reach_low_[k];
    }
}

void Contour::reach_over(Vec3 lo, Vec3 hi, std::vector<Stock::MoveReach>& out) const {
    const double span = B * s_.resolution();
    const Vec3 o = s_.corner_position(0, 0, 0);
    const double cx = 0.5 * (lo.x + hi.x), cy = 0.5 * (lo.y + hi.y);
    column_reach(std::clamp(int(std::floor((cx - o.x) / span)), 0, s_.bricks_along(0) - 1),
                 std::clamp(int(std::floor((cy - o.y) / span)), 0, s_.bricks_along(1) - 1), hi.z, out);
    const double radius = 0.5 * std::hypot(hi.x - lo.x, hi.y - lo.y);
    out.erase(std::remove_if(out.begin(), out.end(),
                             [&](const Stock::MoveReach& m) { return !(s_.lowest_over(m.move, cx, cy, radius) < hi.z); }),
              out.end());
}

double Contour::field_with_reach(Vec3 p, const std::int32_t* prims, int n,
                                 std::span<const Stock::MoveReach> reach) const {
    double f = -INFINITY;
    for (int q = 0; q < n; ++q) f = std::max(f, field(prims[q], p, nullptr));
    for (const Stock::MoveReach& m : reach) {
        if (m.low >= p.z) break;
        if (m.may_hold(p.x, p.y, p.z)) f = std::max(f, field(m.move, p, nullptr));
    }
    return f;
}

void Contour::cells_of(std::size_t i, double simplify) {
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
    std::vector<Qef> cell_qef;  // simplifying: the one-sheet cells' QEFs, by cell (the others' stay empty)
    std::vector<Vec3> leaf_pos;
    std::vector<VertexHome> leaf_home;
    std::vector<Box3> leaf_span;  // the box of each leaf vertex's crossings
    for (int k = 0; k < B; ++k)
        for (int j = 0; j < B; ++j)
            for (int ii = 0; ii < B; ++ii) {
                int I = I0 + ii, J = J0 + j, K = K0 + k;
                if (!in_grid_cell(I, J, K)) continue;
                int mask = cube_mask(signs, ii, j, k);
                if (mask == 0 || mask == 255) continue;
                Cell c;
                c.local = std::uint16_t(Stock::local(ii, j, k));
                c.pattern = std::uint16_t(cube::pattern_index(mask, joined_faces(I, J, K, mask)));
                const cube::Pattern& p = cube::pattern_at(c.pattern);
                Qef q[4];
                Box3 span[4];
                for (int e = 0; e < 12; ++e) {
                    int lp = p.edge_loop[e];
                    if (lp < 0) continue;
                    int c0 = cube::edge_corner(e, 0);
                    const Crossing* x = crossing(I + (c0 & 1), J + ((c0 >> 1) & 1), K + (c0 >> 2), e >> 2);
                    span[lp].add(x->p);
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
                    leaf_span.push_back(span[lp]);
                }
                if (simplify > 0) cell_qef.push_back(q[0]);
                out.cells.push_back(c);
            }
    PrimHalo halo;
    load_prims(bi, bj, bk, halo);
    // the moves that may cut the brick's vertices (up to half a cell outside its cells)
    std::vector<Stock::MoveReach> reach;
    if (!out.cells.empty()) column_reach(bi, bj, s_.corner_position(0, 0, K0 + B).z + 0.5 * h, reach);
    std::vector<std::array<std::int32_t, 4>> leaf_vert;  // simplifying: the cells' leaf vertices
    if (simplify > 0)
        for (const Cell& c : out.cells) leaf_vert.push_back({c.vert[0], c.vert[1], c.vert[2], c.vert[3]});
    for (bool refused = true; refused;) {
        refused = false;
        // Octree simplification inside the brick: levels 1..3 (2, 4, 8 cells a side).
        // state: 0 no surface, 1 one vertex (mergeable), 2 not mergeable.
        std::vector<std::uint8_t> state[4];
        std::vector<Qef> nq[4];
        std::vector<Vec3> npos[4];
        std::vector<std::int32_t> nvid[4];
        int top = 0;
        if (simplify > 0) {
            state[0].assign(512, 0);
            nq[0].resize(512);
            for (std::size_t ci = 0; ci < out.cells.size(); ++ci) {
                const Cell& c = out.cells[ci];
                // A cell with a joined face is not merged: the merge's topology test knows the signs only.
                int lc = cube::pattern_at(c.pattern).loop_count;
                state[0][c.local] = lc == 1 && c.pattern < 256 ? 1 : 2;
                nq[0][c.local] = cell_qef[ci];
            }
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
        // Emit vertices: a cell uses the coarsest merged node above it, else its own. A merged
        // vertex that does not reach the surface (kStuck) is refused: its node is not merged
        // again, and the brick's vertices are emitted anew (bounded error: a merged vertex is on
        // the surface, or the finer cells' vertices stand).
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
                    int np = block_prims(halo, I0 + x * S, J0 + y * S, K0 + z * S, S, prims);
                    const Qef& mq = nq[repL][std::size_t(repId)];
                    double off;
                    out.verts.push_back(onto_surface_from(npos[repL][std::size_t(repId)] + origin, mq.mass() + origin,
                                                          prims, np, lo, lo + Vec3{S * h, S * h, S * h}, reach, &off));
                    if (off > kStuck * h) {
                        const auto node = std::int16_t(repL * 512 + repId);
                        auto& un = out.unmergeable;
                        un.insert(std::lower_bound(un.begin(), un.end(), node), node);
                        refused = true;
                    }
                    out.homes.push_back({lo, lo + Vec3{S * h, S * h, S * h}, mq.mass() + origin, mq.min_nz >= kUpward,
                                         std::int16_t(repL * 512 + repId)});
                }
                c.vert[0] = vid;
            } else {
                int lc = cube::pattern_at(c.pattern).loop_count;
                for (int lp = 0; lp < lc; ++lp) {
                    Vec3 v = leaf_pos[std::size_t(c.vert[lp])] + origin;
                    std::int32_t prims[kCellPrims];
                    int np = block_prims(halo, I0 + lx, J0 + ly, K0 + lz, 1, prims);
                    if (lc == 1) {  // onto the surface, where the QEF minimiser may be (half a cell around it)
                        Vec3 lo = s_.corner_position(I0 + lx, J0 + ly, K0 + lz);
                        const Vec3 margin{0.5 * h, 0.5 * h, 0.5 * h};
                        v = onto_surface_from(v, leaf_home[std::size_t(c.vert[lp])].mass, prims, np, lo - margin,
                                              lo + Vec3{h, h, h} + margin, reach);
                    } else {  // one of several sheets: onto the surface within the box of its own crossings
                        const Box3& span = leaf_span[std::size_t(c.vert[lp])];
                        v = onto_surface_from(v, leaf_home[std::size_t(c.vert[lp])].mass, prims, np, span.lo, span.hi,
                                              reach);
                    }
                    out.homes.push_back(leaf_home[std::size_t(c.vert[lp])]);
                    c.vert[lp] = std::int32_t(out.verts.size());
                    out.verts.push_back(v);
                }
            }
        }
        if (refused) {
            out.verts.clear();
            out.homes.clear();
            for (std::size_t ci = 0; ci < out.cells.size(); ++ci)
                std::copy_n(leaf_vert[ci].data(), 4, out.cells[ci].vert);
        }
    }
}

}  // namespace intaglio::contour
