// Offsets, pocket levels and V-carve paths of a nested outline region, all
// read off one Voronoi diagram of the outline segments.
//
// The region is the even-odd interior of the prepared loops (outline.hpp):
// material lies on the left of every loop. The diagram is built once over all
// loop segments (their end points become point sites by themselves).
//
// Offsets. Every diagram half-edge is monotone in clearance, so the offset at
// distance t crosses a half-edge at most once, at the closed-form parameter
// curve_param_at_clearance(). A vertex counts as "above" when its clearance is
// > t (vertices at infinity are above), which is the same as offsetting at
// t + epsilon and keeps every face's crossings alternating. Walking a face's
// boundary counter-clockwise, each "down" crossing Q (above -> below) is joined
// to the "up" crossing P before it by the piece of the level set inside that
// face, going Q -> P with the far region (clearance > t) on its left:
//  * a segment face gives the straight line parallel to its segment;
//  * an end-point face gives a clockwise arc of radius t about the end point.
// The walk then crosses to the twin of P's half-edge (a down crossing of the
// next face) and goes on until it closes. Only faces whose site sees material
// at the crossing are started from (a segment face on the left of its
// segment; an end-point face of a reflex vertex). Negative t offsets the
// complement the same way and reverses the loops, so every returned loop has
// its region (the eroded or dilated material) on the left: outer loops
// counter-clockwise, holes clockwise.
//
// V-carve. The medial axis is the set of diagram edges inside the material
// minus (a) separators (edges between a segment's face and the face of one of
// its own end points: the distance is smooth across them) and (b) edges
// between two segment faces whose segments run nearly the same way
// (dot(direction_a, direction_b) > cos(filter_angle)): these are the spikes
// a sampled convex curve sends towards each of its vertices, and the bisector
// of a corner that turns by less than filter_angle. The same holds for an
// end point whose two segments turn by less than filter_angle against a site
// running the same way: a densely sampled curve whose points wobble (float32
// coordinates: at 30,000 points a 40 mm circle has hundreds of reflex vertices
// turning by 1e-4 rad) would otherwise send a spike from each of them deep
// into the region. Corners that turn more
// keep their bisector, so the V-bit carves them sharp. The V-bit tip runs at
// z = -clearance / tan(angle / 2). Where the clearance passes
// r0 = max_depth * tan(angle / 2) the axis is cut off at r0 and the V-bit
// instead follows the offset at r0 at z = -max_depth, which carves the walls
// of the flat floor exactly; the floor itself (clearance > r0) is returned as
// pocket offsets for a flat tool.
#pragma once
#include <cstdint>
#include <vector>

#include "common/parallel.hpp"
#include "geometry/vec.hpp"
#include "offset/outline.hpp"
#include "voronoi/voronoi.hpp"

namespace intaglio::offset {

// A line (kind 0) or circular arc (kind 1) of an offset loop, from p0 to p1;
// arcs have their centre c, radius r and turn counter-clockwise when ccw.
struct Piece {
    int kind = 0;
    Vec2 p0, p1, c;
    double r = 0;
    bool ccw = false;
};

struct OffsetLoop {
    std::vector<Piece> pieces;
    std::vector<std::int64_t> cross_edges;  // undirected diagram edge (half-edge / 2) at the start of each piece
};

// A sampled offset loop with its place in the pocket tree.
struct LevelLoop {
    std::vector<Vec2> points;
    int level = 0;      // index of its distance in the list
    int component = -1; // the counter-clockwise loop (same level) whose region it bounds (itself if ccw)
    int parent = -1;    // the counter-clockwise loop of the previous level whose region contains it
                        // (both read off the diagram: see levels())
    bool ccw = true;
    double local_max = 0;  // the largest clearance inside the region this loop bounds (its far side)
};

struct VCarvePaths {
    std::vector<std::vector<Vec3>> paths;  // V-bit chains (open or closed; closed ones repeat the first point)
    std::vector<bool> closed;
    double floor_clearance = 0;            // r0 (infinite when nothing is clamped)
};

class Region {
public:
    // Cleans and nests the loops (prepare_outlines) and builds the diagram.
    Region(const std::vector<Loop>& raw, Progress* progress = nullptr);

    const PreparedOutlines& outlines() const { return prepared_; }
    const voronoi::Diagram& diagram() const { return vd_; }
    // Largest clearance inside the material (the deepest pocket level possible).
    double max_clearance() const { return max_clearance_; }

    std::vector<OffsetLoop> offset(double t) const;
    // Points of a loop within `tolerance` (chords of arcs); closing point not repeated.
    static std::vector<Vec2> sample(const OffsetLoop& loop, double tolerance);

    // Offsets at each distance (>0), nested (see LevelLoop).
    // threads: 0 = all cores; the same bits at any thread count (one task per level).
    std::vector<LevelLoop> levels(const std::vector<double>& distances, double tolerance, int threads = 0) const;

    VCarvePaths vcarve(double half_angle, double max_depth, double tolerance, double filter_angle) const;

    // The medial axis (as for V-carve, edges between segments closer than acos(cos_filter)
    // to parallel left out) clipped to clearance in [lo, hi], as chains with
    // z = clearance * z_scale, sampled within tolerance in 3D; plus, when contour_at is
    // finite, the offset at contour_at (z = contour_at * z_scale) joined to the axis
    // pieces that end there (contour_at must then equal hi).
    VCarvePaths axis_chains(double lo, double hi, double z_scale, double tolerance, double cos_filter,
                            double contour_at) const;

private:
    struct SiteInfo {
        bool segment = false;
        Vec2 a, b;        // segment a -> b (material on the left), or the point in a
        bool reflex = false;  // end-point face: the material wedge is on its side
        int seg = -1;     // segment index (segment faces)
        std::int64_t vertex = -1;  // global loop-vertex id (end-point faces)
        Vec2 d_in, d_out;  // unit directions the outline runs into and out of the site (equal for a segment)
    };
    bool face_material(std::int64_t face, Vec2 at, bool inside) const;
    bool half_edge_on_axis(std::int64_t e, double cos_filter) const;
    Vec2 crossing(std::int64_t e, double t) const;

    PreparedOutlines prepared_;
    voronoi::Diagram vd_;
    std::vector<SiteInfo> faces_;
    std::vector<Vec2> seg_a_, seg_b_;
    std::vector<std::int64_t> seg_v0_, seg_v1_;  // global vertex ids of segment ends
    std::vector<std::int64_t> v_first_, v_out_;  // CSR: half-edges leaving each diagram vertex
    double far_side_max_from(std::int64_t vertex, double t) const;
    double max_clearance_ = 0;
};

}  // namespace intaglio::offset
