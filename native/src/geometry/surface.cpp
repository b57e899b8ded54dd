#include "geometry/surface.hpp"

#include <algorithm>
#include <string>

#include "common/errors.hpp"

namespace intaglio {

namespace {

const char* axis_name(int a) { return a == 0 ? "x" : (a == 1 ? "y" : "z"); }

double component(const Vec3& v, int axis) { return axis == 0 ? v.x : (axis == 1 ? v.y : v.z); }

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

void TriangleTree::build(const std::vector<Triangle>& triangles) {
    nodes_.clear();
    order_.resize(triangles.size());
    if (triangles.empty()) return;
    std::vector<Box3> boxes(triangles.size());
    std::vector<Vec3> centres(triangles.size());
    for (std::size_t i = 0; i < triangles.size(); ++i) {
        order_[i] = std::uint32_t(i);
        boxes[i] = triangles[i].bounds();
        centres[i] = (boxes[i].lo + boxes[i].hi) * 0.5;
    }
    nodes_.reserve(2 * (triangles.size() / kLeafSize + 1));
    struct Task {
        std::uint32_t node, begin, end;
    };
    std::vector<Task> tasks;
    nodes_.push_back({});
    tasks.push_back({0, 0, std::uint32_t(triangles.size())});
    while (!tasks.empty()) {
        Task task = tasks.back();
        tasks.pop_back();
        Box3 box, centre_box;
        for (std::uint32_t i = task.begin; i < task.end; ++i) {
            box.add(boxes[order_[i]]);
            centre_box.add(centres[order_[i]]);
        }
        nodes_[task.node].box = box;
        std::uint32_t n = task.end - task.begin;
        if (n <= kLeafSize) {
            nodes_[task.node].first = task.begin;
            nodes_[task.node].count = n;
            continue;
        }
        // Split on the longer XY extent: cutters query XY footprints.
        int axis = (centre_box.hi.x - centre_box.lo.x) >= (centre_box.hi.y - centre_box.lo.y) ? 0 : 1;
        std::uint32_t mid = task.begin + n / 2;
        std::nth_element(order_.begin() + task.begin, order_.begin() + mid, order_.begin() + task.end,
                         [&](std::uint32_t a, std::uint32_t b) {
                             double ca = component(centres[a], axis), cb = component(centres[b], axis);
                             return ca < cb || (ca == cb && a < b);
                         });
        std::uint32_t left = std::uint32_t(nodes_.size());
        nodes_.push_back({});
        nodes_.push_back({});
        nodes_[task.node].first = left;
        nodes_[task.node].count = 0;
        tasks.push_back({left, task.begin, mid});
        tasks.push_back({left + 1, mid, task.end});
    }
}

}  // namespace intaglio
