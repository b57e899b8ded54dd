#include "geometry/surface.hpp"

#include <algorithm>
#include <string>

#include "common/errors.hpp"

namespace intaglio {

namespace {

const char* axis_name(int a) { return a == 0 ? "x" : (a == 1 ? "y" : "z"); }


}  // namespace

Surface::Surface(const double* vertices, std::size_t n_vertices, const std::int64_t* triangles,
                 std::size_t n_triangles)
    : vertex_count_(n_vertices), input_triangle_count_(n_triangles) {
    std::vector<Vec3> verts(n_vertices);
    for (std::size_t i = 0; i < n_vertices; ++i) {
        verts[i] = {vertices[3 * i], vertices[3 * i + 1], vertices[3 * i + 2]};
        for (int a = 0; a < 3; ++a) {
            double c = vertices[3 * i + std::size_t(a)];
            if (!std::isfinite(c)) {
                throw InputError("vertex " + std::to_string(i) + " has a " +
                                 (std::isnan(c) ? "NaN" : "infinite") + " " + axis_name(a) +
                                 " coordinate");
            }
        }
    }
    triangles_.reserve(n_triangles);
    for (std::size_t t = 0; t < n_triangles; ++t) {
        std::int64_t idx[3] = {triangles[3 * t], triangles[3 * t + 1], triangles[3 * t + 2]};
        for (int k = 0; k < 3; ++k) {
            if (idx[k] < 0 || std::size_t(idx[k]) >= n_vertices) {
                throw InputError("triangle " + std::to_string(t) + " refers to vertex " +
                                 std::to_string(idx[k]) + ", but there are only " +
                                 std::to_string(n_vertices) + " vertices");
            }
        }
        if (idx[0] == idx[1] || idx[1] == idx[2] || idx[0] == idx[2]) {
            ++degenerate_count_;
            continue;
        }
        Triangle tri;
        tri.p = {verts[std::size_t(idx[0])], verts[std::size_t(idx[1])], verts[std::size_t(idx[2])]};
        Vec3 n = cross(tri.p[1] - tri.p[0], tri.p[2] - tri.p[0]);
        double len = norm(n);
        // Zero area (coincident or collinear corners), relative to the edge lengths.
        double scale = std::max({norm2(tri.p[1] - tri.p[0]), norm2(tri.p[2] - tri.p[0]),
                                 norm2(tri.p[2] - tri.p[1])});
        if (!(len > 1e-14 * scale) || scale == 0.0) {
            ++degenerate_count_;
            continue;
        }
        n = n / len;
        if (n.z < 0) n = -n;  // drop-cutter and waterline only need the facet plane
        tri.normal = n;
        tri.source_index = std::int32_t(t);
        triangles_.push_back(tri);
        bounds_.add(tri.bounds());
    }
    tree_.build(triangles_);
}

namespace {

// Spreads the 32 bits of v to the even bits of a 64-bit word.
std::uint64_t spread_bits(std::uint32_t v) {
    std::uint64_t x = v;
    x = (x | (x << 16)) & 0x0000FFFF0000FFFFull;
    x = (x | (x << 8)) & 0x00FF00FF00FF00FFull;
    x = (x | (x << 4)) & 0x0F0F0F0F0F0F0F0Full;
    x = (x | (x << 2)) & 0x3333333333333333ull;
    x = (x | (x << 1)) & 0x5555555555555555ull;
    return x;
}

}  // namespace

// Triangles are put in Morton (Z-curve) order of their XY box centres, so
// that halving any range of that order halves a region of the plane; the tree
// then splits every range at its middle (a balanced tree, leaves of at most
// kLeafSize spatially close triangles) and gets its boxes bottom-up. One sort,
// no per-level scans: a million triangles take a fraction of a second.
void TriangleTree::build(const std::vector<Triangle>& triangles) {
    nodes_.clear();
    order_.resize(triangles.size());
    if (triangles.empty()) return;
    const std::size_t n = triangles.size();
    std::vector<Box3> boxes(n);
    double xlo = INFINITY, ylo = INFINITY, xhi = -INFINITY, yhi = -INFINITY;
    for (std::size_t i = 0; i < n; ++i) {
        boxes[i] = triangles[i].bounds();
        const double cx = 0.5 * (boxes[i].lo.x + boxes[i].hi.x), cy = 0.5 * (boxes[i].lo.y + boxes[i].hi.y);
        xlo = cx < xlo ? cx : xlo;
        xhi = cx > xhi ? cx : xhi;
        ylo = cy < ylo ? cy : ylo;
        yhi = cy > yhi ? cy : yhi;
    }
    // one scale for both axes keeps the curve's halvings square
    const double extent = std::max(xhi - xlo, yhi - ylo);
    const double scale = extent > 0 ? 4294967295.0 / extent : 0.0;
    struct Key {
        std::uint64_t code;
        std::uint32_t index;
    };
    std::vector<Key> keys(n);
    for (std::size_t i = 0; i < n; ++i) {
        const double cx = 0.5 * (boxes[i].lo.x + boxes[i].hi.x), cy = 0.5 * (boxes[i].lo.y + boxes[i].hi.y);
        const auto qx = std::uint32_t(std::min(4294967295.0, (cx - xlo) * scale));
        const auto qy = std::uint32_t(std::min(4294967295.0, (cy - ylo) * scale));
        keys[i] = {spread_bits(qx) | (spread_bits(qy) << 1), std::uint32_t(i)};
    }
    std::sort(keys.begin(), keys.end(), [](const Key& a, const Key& b) {
        return a.code < b.code || (a.code == b.code && a.index < b.index);
    });
    std::vector<Box3> sorted(n);
    for (std::size_t i = 0; i < n; ++i) {
        order_[i] = keys[i].index;
        sorted[i] = boxes[keys[i].index];
    }
    boxes.clear();
    boxes.shrink_to_fit();

    nodes_.reserve(2 * (n / kLeafSize + 1));
    struct Task {
        std::uint32_t node, begin, end;
    };
    std::vector<Task> tasks;
    nodes_.push_back({});
    tasks.push_back({0, 0, std::uint32_t(n)});
    while (!tasks.empty()) {
        Task task = tasks.back();
        tasks.pop_back();
        const std::uint32_t count = task.end - task.begin;
        if (count <= kLeafSize) {
            nodes_[task.node].first = task.begin;
            nodes_[task.node].count = count;
            continue;
        }
        const std::uint32_t mid = task.begin + count / 2;
        const auto left = std::uint32_t(nodes_.size());
        nodes_.push_back({});
        nodes_.push_back({});
        nodes_[task.node].first = left;
        nodes_[task.node].count = 0;
        tasks.push_back({left, task.begin, mid});
        tasks.push_back({left + 1, mid, task.end});
    }
    // children are always created after their parent: fill boxes backwards
    for (std::size_t k = nodes_.size(); k-- > 0;) {
        Node& node = nodes_[k];
        Box3 box;
        if (node.is_leaf()) {
            for (std::uint32_t i = node.first; i < node.first + node.count; ++i) box.add(sorted[i]);
        } else {
            box.add(nodes_[node.first].box);
            box.add(nodes_[node.first + 1].box);
        }
        node.box = box;
    }
}

}  // namespace intaglio
