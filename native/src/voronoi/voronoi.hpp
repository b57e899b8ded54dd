// Voronoi diagram of points and line segments in the plane.
//
// Algorithm: incremental, topology-oriented construction in the spirit of
// Sugihara-Iri and Held's VRONI (also what OpenVoronoi does). All points
// (isolated points and segment end points, duplicates merged) are inserted
// first, in Hilbert order, then the segments in a fixed pseudo-random order
// (rounds of doubling size, each in Hilbert order of the midpoints), which keeps
// the expected work of a randomized incremental construction.
// Each insertion marks the old vertices in conflict with the new site ("IN")
// by growing a tree from a seed; a vertex is only marked when the marked set
// stays a tree (for points also: every face keeps one contiguous conflict run;
// for segments an edge whose middle is not in conflict gets a temporary split
// vertex), so the graph stays a valid planar map whatever the rounding does. New vertices are
// placed by a bracketed one-dimensional solve on the old edge they split,
// so they always lie on that edge. Combinatorial decisions at segment end
// points (which edges of a shared end point a new segment removes) use exact
// orientation predicates on the input coordinates.
//
// Sites seen by the diagram: every distinct point (an isolated input point or a
// segment end point) and every open segment. The face of an open segment is the
// set of points whose nearest site is the segment's interior; the end points
// own their own faces (which may vanish, e.g. at the convex side of a corner).
//
// Output (Diagram below), all numpy-ready flat arrays:
//  * vertices: position, clearance (distance to the nearest sites) and kind:
//      VERTEX_REGULAR  a vertex with >= 3 sites at its clearance,
//      VERTEX_ENDPOINT a segment end point (clearance 0); degree 2 or more,
//      VERTEX_APEX     a degree-2 vertex splitting an edge at its clearance
//                      minimum, so every edge is monotone in clearance.
//  * half-edges, in twin pairs (twin(e) == e ^ 1): origin vertex (-1: the
//    half-edge comes from infinity), next and prev (counter-clockwise around
//    its face, the face being on its left; an unbounded face's chain links the
//    edge going to infinity to the edge coming back from infinity), face.
//    Each half-edge carries its curve (kind + parameters, stored once per twin pair)
//    and u0/u1, the curve parameter at its origin and at its destination
//    (+-inf for an infinite end).
//  * faces: the site (kind POINT = an input point index, SEGMENT = the open
//    segment with that index, ENDPOINT = a segment end point that is not an input
//    point: segment index + end 0/1), and one half-edge of its boundary.
//
// Numerics and limits (be aware when building on this):
//  * Input points closer than 1e-12 of the drawing extent to another one merge
//    (exact duplicates always do); a segment whose ends merge is an error.
//  * Infinity is emulated by three far sites at 1e4 drawing extents: a true
//    vertex farther out than about that (circumcentre of nearly collinear hull
//    points) is reported as the edge going to infinity instead.
//  * Vertices are placed to about 1e-15 of the drawing size when well
//    conditioned; near-degenerate ones (near-cocircular sites, tangencies) to
//    about 1e-9 of it. The topology is always a valid planar map.
//  * Directions at a shared segment end point closer than 1e-7 rad to
//    collinear are treated as collinear (the end point's sliver face is dropped
//    and the bisector is the perpendicular through the end point).
//  * An end point or isolated point closer than 1e-12 of the extent to another
//    segment's interior is an error (like the merge tolerance for points).
//  * The build runs relative to a power-of-two shift near the drawing's centre
//    (differences exact), so a drawing far from the origin is as well
//    conditioned as one at it.
//
// Curves, parameter u along a unit direction d from a base point o:
//   CURVE_LINE     (point-point bisector)   x(u) = o + u d,  clearance sqrt(a^2+u^2)
//   CURVE_PARABOLA (point-segment)          x(u) = o + u d + c(u) n,
//                                           clearance c(u) = (u^2 + a^2) / (2a)
//                                           (o: foot of the focus on the line, n: unit
//                                           normal towards the focus, side * perp(d)
//                                           (curve_normal), a: focus distance)
//   CURVE_LINEAR   (segment-segment bisector, separators at segment end points)
//                                           x(u) = o + u d,  clearance c0 + c1 u
// so the point of an edge at clearance t is found in closed form (edge_point).
// Every edge is monotone in clearance between its two vertices (apex vertices
// split the ones that are not); a CURVE_LINEAR with c1 == 0 (between parallel
// segments) has constant clearance.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "common/parallel.hpp"
#include "geometry/vec.hpp"

namespace intaglio::voronoi {

enum : std::int8_t { CURVE_LINE = 0, CURVE_PARABOLA = 1, CURVE_LINEAR = 2 };
enum : std::int8_t { VERTEX_REGULAR = 0, VERTEX_ENDPOINT = 1, VERTEX_APEX = 2 };
enum : std::int8_t { SITE_POINT = 0, SITE_SEGMENT = 1, SITE_ENDPOINT = 2 };

// 64 bytes: the builder keeps one per edge and reads it on every conflict test.
struct Curve {
    std::int8_t kind = CURVE_LINE;
    std::int8_t side = 0;  // CURVE_PARABOLA: the normal n towards the focus is side * perp(d), side +-1
    Vec2 o, d;
    double a = 0, c0 = 0, c1 = 0;
};
// n of a CURVE_PARABOLA (zero for the other kinds)
inline Vec2 curve_normal(const Curve& c) {
    if (c.kind != CURVE_PARABOLA) return {0, 0};
    return c.side > 0 ? Vec2(-c.d.y, c.d.x) : Vec2(c.d.y, -c.d.x);
}

inline double curve_clearance(const Curve& c, double u) {
    switch (c.kind) {
        case CURVE_LINE: return std::sqrt(c.a * c.a + u * u);
        case CURVE_PARABOLA: return (u * u + c.a * c.a) / (2 * c.a);
        default: return c.c0 + c.c1 * u;
    }
}
inline Vec2 curve_point(const Curve& c, double u) {
    if (c.kind == CURVE_PARABOLA) return c.o + c.d * u + curve_normal(c) * curve_clearance(c, u);
    return c.o + c.d * u;
}
// The parameter in [min(u0,u1), max(u0,u1)] where the curve has clearance t,
// or NaN when the edge does not reach t (tolerance: 1e-12 of t).
double curve_param_at_clearance(const Curve& c, double u0, double u1, double t);

struct Diagram {
    // vertices
    std::vector<double> vxy;          // 2 per vertex
    std::vector<double> vclear;       // clearance
    std::vector<std::int8_t> vkind;   // VERTEX_*
    // half-edges (twin = e ^ 1)
    std::vector<std::int64_t> e_origin, e_next, e_prev, e_face;
    std::vector<Curve> e_curve;       // one per twin pair (half-edges 2k, 2k+1): see curve()
    std::vector<double> e_u;          // 2 per half-edge: u at origin, u at destination
    // faces
    std::vector<std::int8_t> f_kind;  // SITE_*
    std::vector<std::int64_t> f_index, f_end, f_edge;

    std::size_t half_edges() const { return e_origin.size(); }
    const Curve& curve(std::int64_t h) const { return e_curve[std::size_t(h) >> 1]; }  // of half-edge h
};

// What a build counted and how long its phases took (BuildOptions::stats).
struct BuildStats {
    std::size_t walk_steps = 0;      // steps of the nearest-site walks that locate point sites
    std::size_t vertex_tests = 0;    // vertices tested for joining a conflict region
    std::size_t region_vertices = 0; // vertices removed by all insertions (sum of region sizes)
    std::size_t largest_region = 0;  // most vertices removed by one insertion
    std::size_t cut_edges = 0;       // edges cut by new faces (one new vertex each)
    std::size_t solver_steps = 0;    // iterations placing those vertices
    std::size_t vertex_slots = 0, half_edge_slots = 0;  // storage at the end (with freed slots)
    double seconds_prepare = 0, seconds_points = 0, seconds_segments = 0, seconds_output = 0;
};

// Developer switches of one build. None of them changes the diagram or the
// decisions made while building it; each build has its own (no globals), so
// builds may run concurrently.
struct BuildOptions {
    // Check the structure (links, faces as single cycles, vertex clearances, the
    // side of each edge each face lies on) after every insertion; the first
    // insertion that breaks it throws, naming it. Costs O(diagram) per insertion.
    bool validate = false;
    // Write the decisions made while inserting this site to `log` (the site
    // number the validation messages name: 3 far sites, then the distinct
    // points in Hilbert order, then the segments in input order).
    int trace_site = -1;
    std::string* log = nullptr;  // validation notes and the trace (appended)
    BuildStats* stats = nullptr;  // filled at the end of the build
};

// points: np x 2, segments: ns x 2 x 2 (row-major doubles). Throws InputError on
// NaN/inf, zero-length segments, segments that cross, overlap or touch another
// segment's interior, and points on a segment's interior (naming the elements).
// Duplicate points are merged (the face names the first input point, input points
// before segment end points).
Diagram build_voronoi(const double* points, std::size_t np, const double* segments, std::size_t ns,
                      Progress* progress = nullptr, const BuildOptions& options = {});

}  // namespace intaglio::voronoi
