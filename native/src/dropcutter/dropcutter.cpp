// Batch drop-cutter over the Surface's triangle tree.
//
// Each query walks the tree, entering only nodes whose XY box is within the
// cutter radius and whose top, lowered by the profile height at the box's
// nearest XY distance, is above the best tip height found so far; so the work
// per point grows with the triangles under the cutter that could still matter,
// not with the mesh. Points are processed in fixed chunks; inside a chunk each
// point first tries the triangle that held the previous point (neighbouring
// points along a raster line usually rest on the same or an adjacent
// triangle), which gives a high starting height and prunes most of the walk.
// The result is the maximum over all candidates, so it does not depend on the
// order, the seed or the thread count; the contact reported for exact ties is
// the first found, which depends only on the chunk (fixed by the input size).
#include "dropcutter/dropcutter.hpp"

#include <cmath>
#include <string>
#include <vector>

#include "common/errors.hpp"
#include "dropcutter/triangle_drop.hpp"

namespace intaglio {

namespace {

using dropcutter::Contact;
using dropcutter::DropQuery;
using dropcutter::Profile;

constexpr std::size_t kChunk = 256;


template <CutterKind K>
void run(const Surface& surface, const Profile& P, const double* xy, std::size_t n, double floor, int threads,
         Progress* progress, DropCutterOutput out) {
    const auto& tris = surface.triangles();
    const TriangleTree& tree = surface.tree();
    parallel_for(n, kChunk, threads, progress, [&](std::size_t begin, std::size_t end) {
        std::int32_t seed = -1;
        for (std::size_t i = begin; i < end; ++i) {
            if (progress && ((i - begin) & 63) == 0 && progress->cancelled()) return;
            DropQuery<K> q(P, Vec2{xy[2 * i], xy[2 * i + 1]}, floor);
            if (seed >= 0) q.triangle_pruned(tris[std::size_t(seed)], seed);
            tree.walk_scored([&](const TriangleTree::Node& node) { return q.box_bound(node.box); },
                             [&](double bound) { return bound > q.best.z; },
                             [&](std::uint32_t ti) {
                                 if (std::int32_t(ti) != seed) q.triangle_pruned(tris[ti], std::int32_t(ti));
                             });
            const Contact& best = q.best;
            if (best.kind != dropcutter::kNoContact) seed = best.triangle;
            out.z[i] = best.z;
            if (out.contact) {
                out.contact[3 * i] = best.cc.x;
                out.contact[3 * i + 1] = best.cc.y;
                out.contact[3 * i + 2] = best.cc.z;
            }
            if (out.kind) out.kind[i] = best.kind;
        }
    });
}

}  // namespace

void drop_cutter(const Surface& surface, const CutterShape& cutter, const double* xy, std::size_t n,
                 double floor, int threads, Progress* progress, DropCutterOutput out) {
    if (std::isnan(floor) || floor == INFINITY)
        throw InputError("drop_cutter: floor must be a number or -inf, got " + std::string(std::isnan(floor) ? "NaN" : "+inf"));
    if (surface.triangles().empty()) {
        if (surface.input_triangle_count() == 0)
            throw InputError("drop_cutter: the surface has no triangles");
        throw InputError("drop_cutter: the surface has no usable triangles (all " +
                         std::to_string(surface.input_triangle_count()) + " are degenerate)");
    }
    for (std::size_t i = 0; i < n; ++i) {
        for (int a = 0; a < 2; ++a) {
            double v = xy[2 * i + std::size_t(a)];
            if (!std::isfinite(v))
                throw InputError("drop_cutter: point " + std::to_string(i) + " has a" +
                                 (std::isnan(v) ? " NaN " : "n infinite ") + (a == 0 ? "x" : "y") + " coordinate");
        }
    }
    if (progress) progress->set_total(n);
    const Profile P(cutter);
    switch (cutter.kind) {
        case CutterKind::Flat: run<CutterKind::Flat>(surface, P, xy, n, floor, threads, progress, out); break;
        case CutterKind::Ball: run<CutterKind::Ball>(surface, P, xy, n, floor, threads, progress, out); break;
        case CutterKind::Bull: run<CutterKind::Bull>(surface, P, xy, n, floor, threads, progress, out); break;
        case CutterKind::V: run<CutterKind::V>(surface, P, xy, n, floor, threads, progress, out); break;
        case CutterKind::TaperedBall:
            run<CutterKind::TaperedBall>(surface, P, xy, n, floor, threads, progress, out);
            break;
    }
}

}  // namespace intaglio
