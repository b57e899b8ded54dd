// Contouring the stock's field: dual contouring (with octree simplification)
// and marching cubes, sharing the exact edge crossings. This file: the crossings,
// the two meshes' passes and their assembly; the vertices are placed in
// mesh_vertices.cpp and kept from folding in mesh_folds.cpp.
#include "simulation/mesh_contour.hpp"

#include <atomic>

namespace intaglio::contour {

void Contour::find_crossings() {
    parallel_for(alloc_.size(), 2, threads_, progress_, [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) crossings_of(i);
    });
}

SimMesh Contour::dual(double simplify) {
    index_reach();
    parallel_for(alloc_.size(), 2, threads_, progress_, [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) cells_of(i, simplify);
    });
    std::vector<std::uint8_t> fresh(alloc_.size(), 1);
    gather_vertices(fresh);
    std::vector<std::uint8_t> check(alloc_.size(), 1);
    for (int pass = 0;; ++pass) {
        std::vector<std::int32_t> still = unfold(check);
        // A cell's vertex that no position unfolds: the merged vertices it shares a triangle
        // with are split too (finer vertices around it may let it unfold).
        std::vector<std::int32_t> leaves;
        for (std::int32_t id : still)
            if (homes_[std::size_t(id)].node < 0) leaves.push_back(id);
        if (!leaves.empty()) {
            std::vector<std::uint8_t> near(alloc_.size(), 0);
            for (std::int32_t id : leaves) mark_around(slot_of_vertex(id), near);
            std::vector<std::int32_t> tmp;
            for (std::size_t i = 0; i < alloc_.size(); ++i) {
                if (!near[i]) continue;
                const std::vector<std::int32_t>* tris = &cells_[i].tris;
                if (!tris_current_[i]) {  // made before the last renumbering
                    tmp.clear();
                    quads_of(i, tmp, nullptr);
                    tris = &tmp;
                }
                for (std::size_t t = 0; t < tris->size(); t += 3) {
                    const std::int32_t* tri = tris->data() + t;
                    bool has = false;
                    for (int k = 0; k < 3 && !has; ++k) has = std::binary_search(leaves.begin(), leaves.end(), tri[k]);
                    if (!has) continue;
                    for (int k = 0; k < 3; ++k)
                        if (homes_[std::size_t(tri[k])].node >= 0) still.push_back(tri[k]);
                }
            }
            std::sort(still.begin(), still.end());
            still.erase(std::unique(still.begin(), still.end()), still.end());
        }
        // A merged vertex that no position unfolds (or that ends off the surface): split its
        // cube and mesh the brick again.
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
    // The fold checks left each brick's triangles; those made before the last
    // renumbering of the vertices are made again.
    parallel_for(alloc_.size(), 2, threads_, progress_, [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) {
            if (tris_current_[i]) continue;
            cells_[i].tris.clear();
            quads_of(i, cells_[i].tris, nullptr);
        }
    });
    return assemble(verts_, false);
}

void Contour::gather_vertices(const std::vector<std::uint8_t>& fresh) {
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
    parallel_for(alloc_.size(), 256, threads_, nullptr, [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) {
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
    });
    // every brick's triangles (from the vertex numbers before) are out of date
    tris_current_.assign(alloc_.size(), 0);
}

SimMesh Contour::marching_cubes() {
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

void Contour::brick_coords(std::size_t b, int& bi, int& bj, int& bk) const {
    std::size_t nx = std::size_t(s_.bricks_along(0)), ny = std::size_t(s_.bricks_along(1));
    bi = int(b % nx);
    bj = int((b / nx) % ny);
    bk = int(b / (nx * ny));
}

const Crossing* Contour::crossing(int I, int J, int K, int axis, std::int32_t* global) const {
    std::size_t b = s_.brick_index(I >> 3, J >> 3, K >> 3);
    std::int32_t sl = slot_[b];
    if (sl < 0) throw std::logic_error("simulation: sign change next to a brick without values");
    std::uint16_t key = std::uint16_t(Stock::local(I & 7, J & 7, K & 7) * 3 + axis);
    int idx = edges_[std::size_t(sl)].find(key);
    if (idx < 0) throw std::logic_error("simulation: missing edge crossing");
    if (global) *global = xoff_[std::size_t(sl)] + idx;
    return &edges_[std::size_t(sl)].x[std::size_t(idx)];
}

Crossing Contour::make_crossing(int I, int J, int K, int axis, double f0, double f1) const {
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
            double v = field(prims[q], x, &gq);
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
        for (int q = n_base; q < np && !deeper; ++q) deeper = field(prims[q], x, nullptr) > 1e-12;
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

void Contour::crossings_of(std::size_t i) {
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

void Contour::load_signs(int bi, int bj, int bk, std::uint8_t (&m)[9][9][9]) const {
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

int Contour::cube_mask(const std::uint8_t (&m)[9][9][9], int i, int j, int k) {
    int mask = 0;
    for (int c = 0; c < 8; ++c) mask |= m[k + (c >> 2)][j + ((c >> 1) & 1)][i + (c & 1)] << c;
    return mask;
}

int Contour::joined_faces(int I, int J, int K, int mask) const {
    const int amb = cube::ambiguous_faces(mask);
    int joined = 0;
    for (int f = 0; f < 6; ++f) {
        if (!((amb >> f) & 1)) continue;
        const int axis = f >> 1, side = f & 1;
        if (face_joins(I + (axis == 0) * side, J + (axis == 1) * side, K + (axis == 2) * side, axis)) joined |= 1 << f;
    }
    return joined;
}

bool Contour::face_joins(int I, int J, int K, int axis) const {
    const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    std::int32_t corner_prims[1 + 12] = {-1};  // -1: the stock box
    int nc = 1;
    for (int d = -1; d <= 1; ++d)
        for (int c = 0; c < 4; ++c) {
            int g[3] = {I, J, K};
            g[axis] += d;
            g[a1] += c & 1;
            g[a2] += c >> 1;
            if (g[0] < 0 || g[1] < 0 || g[2] < 0 || g[0] >= s_.corners(0) || g[1] >= s_.corners(1) ||
                g[2] >= s_.corners(2))
                continue;
            const std::int32_t pr = s_.prim(g[0], g[1], g[2]);
            if (pr >= 0 && std::find(corner_prims, corner_prims + nc, pr) == corner_prims + nc) corner_prims[nc++] = pr;
        }
    std::int32_t prims[3 * (1 + 12)];  // and their passes' moves before and after them
    const int np = with_chained(corner_prims, nc, prims);
    const double h = s_.resolution();
    Vec3 centre = s_.corner_position(I, J, K);
    const Vec3 step[3] = {{0.5 * h, 0, 0}, {0, 0.5 * h, 0}, {0, 0, 0.5 * h}};
    centre = centre + step[a1] + step[a2];
    double f = -INFINITY;
    for (int q = 0; q < np; ++q) f = std::max(f, field(prims[q], centre, nullptr));
    return f < 0;
}

bool Contour::in_grid_cell(int I, int J, int K) const {
    return I >= 0 && J >= 0 && K >= 0 && I + 1 < s_.corners(0) && J + 1 < s_.corners(1) && K + 1 < s_.corners(2);
}

void Contour::mc_of(std::size_t i) {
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
                const cube::Pattern& p = cube::pattern_at(cube::pattern_index(mask, joined_faces(I, J, K, mask)));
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

SimMesh Contour::assemble(std::vector<Vec3>& verts, bool with_extra) {
    if (with_extra) {
        for (std::size_t i = 0; i < alloc_.size(); ++i) {
            std::int32_t base = std::int32_t(verts.size());
            verts.insert(verts.end(), cells_[i].extra.begin(), cells_[i].extra.end());
            for (std::int32_t& t : cells_[i].tris)
                if (t < 0) t = base + (-1 - t);
        }
    }
    // Vertices are numbered in the order the triangles first use them (unused ones
    // go): each vertex's first place in the triangle list (the least, whichever
    // thread finds it), then the new numbers by runs of bricks, then the triangles.
    std::vector<std::size_t> toff(cells_.size() + 1, 0);
    for (std::size_t i = 0; i < cells_.size(); ++i) toff[i + 1] = toff[i] + cells_[i].tris.size();
    if (toff.back() >= std::size_t(UINT32_MAX)) throw std::length_error("simulation: mesh too large");
    std::vector<std::uint32_t> first(verts.size(), UINT32_MAX);
    constexpr std::size_t kRun = 256;  // bricks
    const std::size_t runs = (cells_.size() + kRun - 1) / kRun;
    parallel_for(cells_.size(), kRun, threads_, nullptr, [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i)
            for (std::size_t k = 0; k < cells_[i].tris.size(); ++k) {
                std::atomic_ref<std::uint32_t> f(first[std::size_t(cells_[i].tris[k])]);
                const auto at = std::uint32_t(toff[i] + k);
                std::uint32_t cur = f.load(std::memory_order_relaxed);
                while (at < cur && !f.compare_exchange_weak(cur, at, std::memory_order_relaxed)) {
                }
            }
    });
    std::vector<std::int32_t> fresh_in_run(runs + 1, 0);  // then: the first new number of each run
    parallel_for(runs, 1, threads_, nullptr, [&](std::size_t r, std::size_t) {
        std::int32_t n = 0;
        for (std::size_t i = r * kRun; i < std::min(cells_.size(), (r + 1) * kRun); ++i)
            for (std::size_t k = 0; k < cells_[i].tris.size(); ++k)
                n += first[std::size_t(cells_[i].tris[k])] == toff[i] + k;
        fresh_in_run[r + 1] = n;
    });
    for (std::size_t r = 0; r < runs; ++r) fresh_in_run[r + 1] += fresh_in_run[r];
    SimMesh out;
    out.vertices.resize(3 * std::size_t(fresh_in_run.back()));
    std::vector<std::int32_t> remap(verts.size(), -1);
    parallel_for(runs, 1, threads_, nullptr, [&](std::size_t r, std::size_t) {
        std::int32_t next = fresh_in_run[r];
        for (std::size_t i = r * kRun; i < std::min(cells_.size(), (r + 1) * kRun); ++i)
            for (std::size_t k = 0; k < cells_[i].tris.size(); ++k) {
                const auto v = std::size_t(cells_[i].tris[k]);
                if (first[v] != toff[i] + k) continue;
                remap[v] = next;
                out.vertices[3 * std::size_t(next)] = verts[v].x;
                out.vertices[3 * std::size_t(next) + 1] = verts[v].y;
                out.vertices[3 * std::size_t(next) + 2] = verts[v].z;
                ++next;
            }
    });
    out.triangles.resize(toff.back());
    parallel_for(cells_.size(), kRun, threads_, nullptr, [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i)
            for (std::size_t k = 0; k < cells_[i].tris.size(); ++k)
                out.triangles[toff[i] + k] = remap[std::size_t(cells_[i].tris[k])];
    });
    return out;
}

}  // namespace intaglio::contour

namespace intaglio {

SimMesh Stock::mesh_dual(double simplify, int threads, Progress* progress) const {
    if (!std::isfinite(simplify) || simplify < 0)
        throw InputError("simplify must be a non-negative QEF error in mm^2");
    contour::Contour c(*this, threads, progress);
    c.find_crossings();
    return c.dual(simplify);
}

SimMesh Stock::mesh_marching_cubes(int threads, Progress* progress) const {
    contour::Contour c(*this, threads, progress);
    c.find_crossings();
    return c.marching_cubes();
}

}  // namespace intaglio
