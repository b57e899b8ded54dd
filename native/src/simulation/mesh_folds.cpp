// The faces of the dual contouring mesh and their repair: each grid edge's quad split
// so that its triangles face the edge's air side, and the vertices of triangles that
// still fold moved into their cells and onto the surface (from their mass point too), then
// leaned up to vertical, then (the cells one above the other) given one xy.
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

int Contour::home_field(const VertexHome& home, std::int32_t* prims, std::vector<Stock::MoveReach>& reach) const {
    const double h = s_.resolution();
    const Vec3 o = s_.corner_position(0, 0, 0);
    reach_over(home.lo, home.hi, reach);
    return block_prims(int(std::lround((home.lo.x - o.x) / h)), int(std::lround((home.lo.y - o.y) / h)),
                       int(std::lround((home.lo.z - o.z) / h)), int(std::lround((home.hi.x - home.lo.x) / h)), prims);
}

std::vector<std::int32_t> Contour::unfold(std::vector<std::uint8_t> check) {
    std::vector<std::vector<std::int32_t>> bad(alloc_.size());
    const double h = s_.resolution();
    std::vector<std::int32_t> moved_merged;
    std::vector<std::pair<std::int32_t, std::int32_t>> stacked;  // align_stacks' pairs so far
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
        std::vector<std::int32_t> folding;  // the folding triangles' vertices, three by three
        for (const auto& b : bad) folding.insert(folding.end(), b.begin(), b.end());
        std::vector<std::int32_t> move = folding;
        std::sort(move.begin(), move.end());
        move.erase(std::unique(move.begin(), move.end()), move.end());
        if (move.empty() || round == kPlaceRounds + kLeanRounds + kAlignRounds) {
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
        for (std::int32_t id : move) mark_around(slot_of_vertex(id), check);  // seen again, moved or not
        if (round >= kPlaceRounds) {
            into_cells(folding, check);
            if (round < kPlaceRounds + kLeanRounds)
                lean_up(folding, check);
            else
                align_stacks(folding, stacked, check);
            continue;
        }
        std::vector<Stock::MoveReach> reach;
        for (std::int32_t id : move) {
            const VertexHome& home = homes_[std::size_t(id)];
            if (home.node >= 0) moved_merged.push_back(id);
            // round 0: from the mean too when stuck off the surface (at a corner of the cell)
            into_home(id, round == 0 ? verts_[std::size_t(id)] : home.mass, round == 0, reach);
        }
    }
}

void Contour::into_home(std::int32_t id, Vec3 target, bool from_mass, std::vector<Stock::MoveReach>& reach) {
    const VertexHome& home = homes_[std::size_t(id)];
    Vec3& v = verts_[std::size_t(id)];
    v = {std::clamp(target.x, home.lo.x, home.hi.x), std::clamp(target.y, home.lo.y, home.hi.y),
         std::clamp(target.z, home.lo.z, home.hi.z)};
    if (!home.single) return;
    std::int32_t prims[kCellPrims];
    const int np = home_field(home, prims, reach);
    v = onto_surface_from(v, home.mass, prims, np, home.lo, home.hi, reach, nullptr, from_mass);
}

bool Contour::stacked_cells(std::int32_t a, std::int32_t b) const {
    const VertexHome &ha = homes_[std::size_t(a)], &hb = homes_[std::size_t(b)];
    if (ha.node >= 0 || hb.node >= 0) return false;
    const double h = s_.resolution();
    auto cells = [h](double u, double w) { return std::lround((u - w) / h); };
    return cells(ha.lo.x, hb.lo.x) == 0 && cells(ha.lo.y, hb.lo.y) == 0 && std::abs(cells(ha.lo.z, hb.lo.z)) == 1;
}

void Contour::into_cells(const std::vector<std::int32_t>& folding, std::vector<std::uint8_t>& check) {
    std::vector<std::int32_t> ids(folding);
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    std::vector<Stock::MoveReach> reach;
    for (std::int32_t id : ids) {
        const VertexHome& home = homes_[std::size_t(id)];
        const Vec3 v = verts_[std::size_t(id)];
        const bool inside = v.x >= home.lo.x && v.x <= home.hi.x && v.y >= home.lo.y && v.y <= home.hi.y &&
                            v.z >= home.lo.z && v.z <= home.hi.z;
        if (home.node >= 0 || inside) continue;
        into_home(id, v, true, reach);
        mark_around(slot_of_vertex(id), check);
    }
}

Vec3 Contour::onto_surface_vertically(std::int32_t id, Vec3 v) const {
    const VertexHome& home = homes_[std::size_t(id)];
    if (!home.single) return v;
    std::int32_t prims[kCellPrims];
    std::vector<Stock::MoveReach> reach;
    const int np = home_field(home, prims, reach);
    auto f = [&](double z) { return field_with_reach({v.x, v.y, z}, prims, np, reach); };
    double lo = home.lo.z, hi = home.hi.z;
    if (f(lo) <= 0 && f(hi) >= 0) {  // the surface crosses the cell over v
        while (hi - lo > kSurface * s_.resolution()) {  // the field rises with z over a height field
            const double mid = 0.5 * (lo + hi);
            if (!(mid > lo && mid < hi)) break;
            (f(mid) < 0 ? lo : hi) = mid;
        }
        v.z = 0.5 * (lo + hi);
    }
    return v;
}

void Contour::lean_up(const std::vector<std::int32_t>& folding, std::vector<std::uint8_t>& check) {
    for (std::size_t t = 0; t < folding.size(); t += 3) {
        const std::int32_t* tri = folding.data() + t;
        bool up = true;
        for (int k = 0; k < 3; ++k) up = up && homes_[std::size_t(tri[k])].upward;
        if (!up) continue;
        Vec3 p[3];
        for (int k = 0; k < 3; ++k) p[k] = verts_[std::size_t(tri[k])];
        const double nz = (p[1].x - p[0].x) * (p[2].y - p[0].y) - (p[1].y - p[0].y) * (p[2].x - p[0].x);
        if (!(nz < 0)) continue;  // it folds the other way: into_cells' part
        // n.z (twice the triangle's area seen from above) grows by w_k x m_k when vertex k moves
        // by m_k in xy, w_k the side opposite it: the least moves (by the sum of their squares)
        // that bring it to zero are m_k = -n.z / sum |w|^2 (w_k.y, -w_k.x)
        double wx[3], wy[3], sum = 0;
        for (int k = 0; k < 3; ++k) {
            const bool movable = homes_[std::size_t(tri[k])].node < 0;  // a merged vertex is split instead
            wx[k] = movable ? p[(k + 1) % 3].x - p[(k + 2) % 3].x : 0;
            wy[k] = movable ? p[(k + 1) % 3].y - p[(k + 2) % 3].y : 0;
            sum += wx[k] * wx[k] + wy[k] * wy[k];
        }
        if (!(sum > 0)) continue;
        const double lambda = -nz / sum;
        for (int k = 0; k < 3; ++k) {
            if (wx[k] == 0 && wy[k] == 0) continue;
            const VertexHome& home = homes_[std::size_t(tri[k])];
            Vec3& v = verts_[std::size_t(tri[k])];
            v.x = std::clamp(v.x + lambda * wy[k], home.lo.x, home.hi.x);
            v.y = std::clamp(v.y - lambda * wx[k], home.lo.y, home.hi.y);
            v = onto_surface_vertically(tri[k], v);
            mark_around(slot_of_vertex(tri[k]), check);
        }
    }
}

void Contour::align_stacks(const std::vector<std::int32_t>& folding,
                           std::vector<std::pair<std::int32_t, std::int32_t>>& stacked, std::vector<std::uint8_t>& check) {
    for (std::size_t t = 0; t < folding.size(); t += 3) {
        const std::int32_t* tri = folding.data() + t;
        bool cells_only = true;  // a triangle with a merged vertex is left to the split of its cube
        for (int k = 0; k < 3; ++k) cells_only = cells_only && homes_[std::size_t(tri[k])].node < 0;
        for (int k = 0; k < 3 && cells_only; ++k)
            if (stacked_cells(tri[k], tri[(k + 1) % 3]))
                stacked.emplace_back(std::min(tri[k], tri[(k + 1) % 3]), std::max(tri[k], tri[(k + 1) % 3]));
    }
    std::sort(stacked.begin(), stacked.end());
    stacked.erase(std::unique(stacked.begin(), stacked.end()), stacked.end());
    // the stacks: the vertices joined by aligned pairs (union-find over their sorted ids)
    std::vector<std::int32_t> ids;
    for (const auto& [a, b] : stacked) ids.insert(ids.end(), {a, b});
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    auto index = [&](std::int32_t id) { return std::size_t(std::lower_bound(ids.begin(), ids.end(), id) - ids.begin()); };
    std::vector<std::size_t> parent(ids.size());
    for (std::size_t i = 0; i < parent.size(); ++i) parent[i] = i;
    auto root = [&](std::size_t i) {
        while (parent[i] != i) i = parent[i] = parent[parent[i]];
        return i;
    };
    for (const auto& [a, b] : stacked) {
        std::size_t ra = root(index(a)), rb = root(index(b));
        if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
    }
    // each stack's mean xy, its members then onto the surface vertically where it crosses their cells there
    std::vector<double> sx(ids.size(), 0), sy(ids.size(), 0), count(ids.size(), 0);
    for (std::size_t i = 0; i < ids.size(); ++i) {
        const Vec3& v = verts_[std::size_t(ids[i])];
        const std::size_t r = root(i);
        sx[r] += v.x;
        sy[r] += v.y;
        count[r] += 1;
    }
    for (std::size_t i = 0; i < ids.size(); ++i) {
        const std::size_t r = root(i);
        Vec3& v = verts_[std::size_t(ids[i])];
        v = onto_surface_vertically(ids[i], {sx[r] / count[r], sy[r] / count[r], v.z});
        mark_around(slot_of_vertex(ids[i]), check);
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
