// The faces of the dual contouring mesh and their repair: each grid edge's quad split
// so that its triangles face the edge's air side, and the vertices of triangles that
// still fold moved into their cells (then onto the surface, then to their mass point).
#include "simulation/mesh_contour.hpp"

namespace intaglio::contour {

const Cell& Contour::cell_at(int I, int J, int K, std::int32_t& slot) const {
    std::size_t b = s_.brick_index(I >> 3, J >> 3, K >> 3);
    slot = slot_[b];
    if (slot < 0) throw std::logic_error("simulation: surface cell in a brick without values");
    const Cell* c = cells_[std::size_t(slot)].find(std::uint16_t(Stock::local(I & 7, J & 7, K & 7)));
    if (!c) throw std::logic_error("simulation: missing surface cell");
    return *c;
}

int Contour::triangulate(const std::int32_t q[4], int axis, double side, std::int32_t t[6]) const {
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

bool Contour::folds(const std::int32_t* t, int axis, double side) const {
    Vec3 a = verts_[std::size_t(t[0])], b = verts_[std::size_t(t[1])], c = verts_[std::size_t(t[2])];
    Vec3 n = cross(b - a, c - a);
    if (comp(n, axis) * side < 0) return true;
    bool up = homes_[std::size_t(t[0])].upward && homes_[std::size_t(t[1])].upward && homes_[std::size_t(t[2])].upward;
    return up && n.z < -kDown * norm(n);
}

std::vector<std::int32_t> Contour::unfold(std::vector<std::uint8_t> check) {
    std::vector<std::vector<std::int32_t>> bad(alloc_.size());
    const double h = s_.resolution();
    const Vec3 o = s_.corner_position(0, 0, 0);
    // the field a vertex of `home` is placed on: its primitives (returns their count) and reach
    auto home_field = [&](const VertexHome& home, std::int32_t* prims, std::vector<Stock::MoveReach>& reach) {
        reach_over(home.lo, home.hi, reach);
        return block_prims(int(std::lround((home.lo.x - o.x) / h)), int(std::lround((home.lo.y - o.y) / h)),
                           int(std::lround((home.lo.z - o.z) / h)), int(std::lround((home.hi.x - home.lo.x) / h)),
                           prims);
    };
    std::vector<std::int32_t> moved_merged;
    for (int round = 0;; ++round) {
        parallel_for(alloc_.size(), 16, threads_, nullptr, [&](std::size_t begin, std::size_t end) {
            for (std::size_t i = begin; i < end; ++i) {
                bad[i].clear();
                if (!check[i]) continue;
                cells_[i].tris.clear();
                quads_of(i, cells_[i].tris, &bad[i]);
                tris_current_[i] = 1;
            }
        });
        std::vector<std::int32_t> move;
        for (const auto& b : bad) move.insert(move.end(), b.begin(), b.end());
        std::sort(move.begin(), move.end());
        move.erase(std::unique(move.begin(), move.end()), move.end());
        if (move.empty() || round == 3) {
            // and the merged vertices the repair moved that end off the surface
            std::sort(moved_merged.begin(), moved_merged.end());
            moved_merged.erase(std::unique(moved_merged.begin(), moved_merged.end()), moved_merged.end());
            std::vector<Stock::MoveReach> reach;
            for (std::int32_t id : moved_merged) {
                const VertexHome& home = homes_[std::size_t(id)];
                std::int32_t prims[kCellPrims];
                const int np = home_field(home, prims, reach);
                if (std::fabs(field_with_reach(verts_[std::size_t(id)], prims, np, reach)) > kStuck * h) move.push_back(id);
            }
            std::sort(move.begin(), move.end());
            move.erase(std::unique(move.begin(), move.end()), move.end());
            return move;
        }
        std::fill(check.begin(), check.end(), 0);
        std::vector<Stock::MoveReach> reach;
        for (std::int32_t id : move) {
            Vec3& v = verts_[std::size_t(id)];
            const VertexHome& home = homes_[std::size_t(id)];
            mark_around(slot_of_vertex(id), check);
            if (home.node >= 0) {
                // The mean would leave a merged vertex off the surface: it stays, and is split if it still folds.
                if (round == 2) continue;
                moved_merged.push_back(id);
            }
            Vec3 target = round == 0 ? v : home.mass;
            v = {std::clamp(target.x, home.lo.x, home.hi.x), std::clamp(target.y, home.lo.y, home.hi.y),
                 std::clamp(target.z, home.lo.z, home.hi.z)};
            if (round < 2 && home.single) {  // onto the surface, in its cell (the last round: the mass point)
                std::int32_t prims[kCellPrims];
                const int np = home_field(home, prims, reach);
                // round 0: from the mean when stuck off the surface (at a corner of the cell)
                v = onto_surface_from(v, home.mass, prims, np, home.lo, home.hi, reach, nullptr, round == 0);
            }
        }
    }
}

std::size_t Contour::slot_of_vertex(std::int32_t id) const {
    return std::size_t(std::upper_bound(voff_.begin(), voff_.end(), id) - voff_.begin()) - 1;
}

void Contour::mark_around(std::size_t i, std::vector<std::uint8_t>& check) const {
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

void Contour::quads_of(std::size_t i, std::vector<std::int32_t>& tris, std::vector<std::int32_t>* folded) const {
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
            int lp = cube::pattern_at(cell.pattern).edge_loop[edge];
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

}  // namespace intaglio::contour
