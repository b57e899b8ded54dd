// Surface: a validated triangle mesh with the spatial index that drop-cutter
// and waterline query. Built once per mesh, then shared read-only by threads.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "geometry/vec.hpp"

namespace intaglio {

struct Box3 {
    Vec3 lo{+INFINITY, +INFINITY, +INFINITY};
    Vec3 hi{-INFINITY, -INFINITY, -INFINITY};
    void add(Vec3 p) {
        // plain comparisons, not std::fmin/fmax (library calls): coordinates are finite
        lo = {p.x < lo.x ? p.x : lo.x, p.y < lo.y ? p.y : lo.y, p.z < lo.z ? p.z : lo.z};
        hi = {p.x > hi.x ? p.x : hi.x, p.y > hi.y ? p.y : hi.y, p.z > hi.z ? p.z : hi.z};
    }
    void add(const Box3& b) { add(b.lo); add(b.hi); }
    bool empty() const { return lo.x > hi.x; }
};

// One usable triangle: its corners, unit normal (pointing to +z where it can)
// and its index in the caller's triangle array (for error messages and results).
struct Triangle {
    std::array<Vec3, 3> p;
    Vec3 normal;
    std::int32_t source_index;
    Box3 bounds() const {
        Box3 b;
        for (const Vec3& v : p) b.add(v);
        return b;
    }
};

// A bounding-volume hierarchy over the triangles. Nodes carry full 3D boxes so
// a query can prune on the XY footprint of a cutter and on heights (a node
// whose top is below the height already found cannot raise it).
class TriangleTree {
public:
    struct Node {
        Box3 box;
        std::uint32_t first = 0;  // leaf: first triangle in order(); inner: left child index
        std::uint32_t count = 0;  // leaf: triangle count; inner: 0 (right child = left + 1)
        bool is_leaf() const { return count != 0; }
    };

    static constexpr std::uint32_t kLeafSize = 6;

    void build(const std::vector<Triangle>& triangles);
    const std::vector<Node>& nodes() const { return nodes_; }
    // Triangle indices (into Surface::triangles()) in tree order; leaves index ranges of it.
    const std::vector<std::uint32_t>& order() const { return order_; }
    bool empty() const { return nodes_.empty(); }

    // Depth-first walk. enter(node) says whether to descend into a node (inner
    // or leaf); leaf triangles are handed to visit(triangle_index). Children
    // are visited nearer-top-first so height queries prune early.
    template <class Enter, class Visit>
    void walk(Enter&& enter, Visit&& visit) const {
        if (nodes_.empty()) return;
        std::uint32_t stack[128];
        int top = 0;
        stack[top++] = 0;
        while (top > 0) {
            const Node& n = nodes_[stack[--top]];
            if (!enter(n)) continue;
            if (n.is_leaf()) {
                for (std::uint32_t i = n.first; i < n.first + n.count; ++i) visit(order_[i]);
            } else {
                std::uint32_t a = n.first, b = n.first + 1;
                // push the lower-topped child first so the higher one is popped first
                if (nodes_[a].box.hi.z > nodes_[b].box.hi.z) std::swap(a, b);
                stack[top++] = a;
                stack[top++] = b;
            }
        }
    }

    // Depth-first walk ordered by a bound: score(node) is an upper bound of
    // what the node can give (-inf: nothing), keep(bound) says whether that
    // is still worth a visit (asked again when the node is popped, since the
    // caller's threshold may have risen). Of two children the higher-scored
    // is visited first; leaf triangles go to visit(triangle_index).
    template <class Score, class Keep, class Visit>
    void walk_scored(Score&& score, Keep&& keep, Visit&& visit) const {
        if (nodes_.empty()) return;
        struct Entry {
            double bound;
            std::uint32_t node;
        };
        Entry stack[128];
        int top = 0;
        const double root = score(nodes_[0]);
        if (keep(root)) stack[top++] = {root, 0};
        while (top > 0) {
            const Entry e = stack[--top];
            if (!keep(e.bound)) continue;
            const Node& n = nodes_[e.node];
            if (n.is_leaf()) {
                for (std::uint32_t i = n.first; i < n.first + n.count; ++i) visit(order_[i]);
                continue;
            }
            Entry a{score(nodes_[n.first]), n.first}, b{score(nodes_[n.first + 1]), n.first + 1};
            if (a.bound > b.bound) std::swap(a, b);  // the higher bound is popped first
            if (keep(a.bound)) stack[top++] = a;
            if (keep(b.bound)) stack[top++] = b;
        }
    }

private:
    std::vector<Node> nodes_;
    std::vector<std::uint32_t> order_;
};

class Surface {
public:
    // vertices: n_vertices x 3 doubles, triangles: n_triangles x 3 indices.
    // Throws InputError on NaN/inf coordinates or out-of-range indices; skips
    // (and counts) degenerate triangles: repeated corners or zero area.
    Surface(const double* vertices, std::size_t n_vertices, const std::int64_t* triangles,
            std::size_t n_triangles);

    const std::vector<Triangle>& triangles() const { return triangles_; }
    const TriangleTree& tree() const { return tree_; }
    const Box3& bounds() const { return bounds_; }
    std::size_t vertex_count() const { return vertex_count_; }
    std::size_t input_triangle_count() const { return input_triangle_count_; }
    std::size_t degenerate_count() const { return degenerate_count_; }

private:
    std::vector<Triangle> triangles_;
    TriangleTree tree_;
    Box3 bounds_;
    std::size_t vertex_count_ = 0;
    std::size_t input_triangle_count_ = 0;
    std::size_t degenerate_count_ = 0;
};

}  // namespace intaglio
