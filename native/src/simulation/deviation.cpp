// Signed deviation of simulated stock points from the target model.
#include <algorithm>
#include <cmath>

#include "simulation/stock.hpp"

namespace intaglio {

namespace {

// Closest point to p on triangle (a, b, c), by the region of the triangle's
// plane that p projects into (vertex, edge or face region).
Vec3 closest_on_triangle(Vec3 p, Vec3 a, Vec3 b, Vec3 c) {
    Vec3 ab = b - a, ac = c - a, ap = p - a;
    double d1 = dot(ab, ap), d2 = dot(ac, ap);
    if (d1 <= 0 && d2 <= 0) return a;
    Vec3 bp = p - b;
    double d3 = dot(ab, bp), d4 = dot(ac, bp);
    if (d3 >= 0 && d4 <= d3) return b;
    double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
    Vec3 cp = p - c;
    double d5 = dot(ab, cp), d6 = dot(ac, cp);
    if (d6 >= 0 && d5 <= d6) return c;
    double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
    double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    double denom = 1.0 / (va + vb + vc);
    return a + ab * (vb * denom) + ac * (vc * denom);
}

double box_distance2(const Box3& bx, Vec3 p) {
    double dx = std::max({bx.lo.x - p.x, 0.0, p.x - bx.hi.x});
    double dy = std::max({bx.lo.y - p.y, 0.0, p.y - bx.hi.y});
    double dz = std::max({bx.lo.z - p.z, 0.0, p.z - bx.hi.z});
    return dx * dx + dy * dy + dz * dz;
}

// Sign of the 2D orientation of q against edge a->b, with the query point
// nudged by (e, e^2) so that exactly one of two triangles sharing an edge
// claims a point on it.
int side(Vec2 a, Vec2 b, Vec2 q) {
    Vec2 d = b - a;
    double w = cross(d, q - a);
    if (w > 0) return 1;
    if (w < 0) return -1;
    if (d.y != 0) return d.y < 0 ? 1 : -1;
    return d.x > 0 ? 1 : -1;
}

}  // namespace

std::vector<double> signed_deviation(const Surface& surface, const double* points, std::size_t n, int threads,
                                     Progress* progress) {
    for (std::size_t i = 0; i < 3 * n; ++i)
        if (!std::isfinite(points[i])) throw InputError("point " + std::to_string(i / 3) + " is not finite");
    if (surface.triangles().empty()) throw InputError("the target surface has no usable triangles");
    std::vector<double> out(n);
    const auto& tris = surface.triangles();
    const TriangleTree& tree = surface.tree();
    if (progress) progress->set_total(n);
    parallel_for(n, 256, threads, progress, [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) {
            Vec3 p{points[3 * i], points[3 * i + 1], points[3 * i + 2]};
            double best = INFINITY;
            tree.walk([&](const TriangleTree::Node& node) { return box_distance2(node.box, p) < best; },
                      [&](std::uint32_t t) {
                          const Triangle& tr = tris[t];
                          Vec3 c = closest_on_triangle(p, tr.p[0], tr.p[1], tr.p[2]);
                          best = std::min(best, norm2(p - c));
                      });
            int crossings = 0;
            Vec2 q = p.xy();
            tree.walk(
                [&](const TriangleTree::Node& node) {
                    return node.box.hi.z >= p.z && node.box.lo.x <= p.x && node.box.hi.x >= p.x &&
                           node.box.lo.y <= p.y && node.box.hi.y >= p.y;
                },
                [&](std::uint32_t t) {
                    const Triangle& tr = tris[t];
                    Vec2 a = tr.p[0].xy(), b = tr.p[1].xy(), c = tr.p[2].xy();
                    double area = cross(b - a, c - a);
                    if (area == 0) return;  // vertical facet: the ray grazes it
                    int s0 = side(a, b, q), s1 = side(b, c, q), s2 = side(c, a, q);
                    if (!(s0 == s1 && s1 == s2)) return;
                    // height of the facet plane above the point
                    double l1 = cross(c - b, q - b) / area, l2 = cross(a - c, q - c) / area;
                    double z = l1 * tr.p[0].z + l2 * tr.p[1].z + (1 - l1 - l2) * tr.p[2].z;
                    if (z > p.z) ++crossings;
                });
            double d = std::sqrt(best);
            out[i] = (crossings & 1) ? -d : d;
        }
    });
    return out;
}

}  // namespace intaglio
