// Private to voronoi/: the state and the steps of the incremental construction
// (see voronoi.hpp for the model). The steps live in files by concern:
//   curves.cpp      bisector curves, conflict measures along them, placing a new vertex on an edge
//   conflict.cpp    growing the conflict region of a new site (which old vertices it removes)
//   insertion.cpp   replacing that region by the new face; inserting points and segments; output
//   input.cpp       input checks: finite coordinates, crossing segments, points on segments
//   build.cpp       merging points, the insertion order, the output arrays, build_voronoi
//   diagnostics.cpp structure validation and the trace of one site's insertion
#pragma once
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "geometry/vec.hpp"
#include "voronoi/predicates.hpp"
#include "voronoi/voronoi.hpp"

namespace intaglio::voronoi::build {

constexpr double INF = std::numeric_limits<double>::infinity();

// Vertex kinds while building (the output keeps REGULAR, END_POINT and APEX).
enum : std::int8_t {
    VK_REGULAR = 0,  // a Voronoi vertex (>= 3 sites at its clearance)
    VK_END = 1,      // a segment end point
    VK_APEX = 2,     // clearance minimum of an edge (added at the end)
    VK_INFINITY = 3, // the one vertex at infinity the far sites' edges run to
    VK_DEAD = 4,     // removed; its slot is on the free list
    VK_SPLIT = 5,    // temporary split of an edge only partly in conflict with a segment
};
enum : std::int8_t { SK_POINT = 0, SK_SEGMENT = 1, SK_FAR = 2 };

// 96 bytes: what a walk reads of a point site (a, face) is in its first 32,
// one cache line; a segment's geometry is in two.
struct alignas(32) Site {
    Vec2 a;                    // point: the point. segment: end a
    int face = -1;             // -1 once the face has vanished
    int end_vertex = -1;       // point: its end point vertex once a segment uses it
    int pa = -1, pb = -1;      // segment: the point sites of its ends
    Vec2 b, d, n;              // segment: end b, unit direction d, left normal n
    double len = 0;            // segment length
    std::int8_t kind = SK_POINT;
    std::int8_t out_kind = SITE_POINT;  // what the output's face names (SITE_*)
    std::int8_t out_end = -1;
    int out_index = -1;
};
static_assert(sizeof(Site) == 96);
// The per-insertion marks live with the vertex and the half-edge they mark (a
// mark holds when it equals the builder's epoch): the conflict search visits a
// vertex or an edge by one cache line, not one per array. A vertex is 64 bytes,
// a twin pair of half-edges 64 bytes (with its curve 128, see HalfEdges).
struct alignas(64) Vertex {
    Vec2 p;
    double clearance = 0;
    double margin = 0;          // distance to the new site - clearance, when margin_epoch is current
    int edge = -1;              // a half-edge leaving it
    unsigned region_epoch = 0;  // in the conflict region
    unsigned margin_epoch = 0;  // margin holds this insertion's value
    int new_face_edge = -1;     // the new face's half-edge leaving it (rebuild)
    std::int8_t kind = VK_REGULAR;
};
struct alignas(32) HalfEdge {
    int origin = -1, next = -1, prev = -1, face = -1;  // face -1: the pair is free
    double u = 0;       // curve parameter at the origin
    unsigned mark = 0;  // even half: the pair is removed; odd half: an end point edge in conflict
    unsigned to_region = 0;  // == epoch: the destination is in the conflict region (read without its vertex)
};

// std::vector storage aligned to cache lines (64 bytes, or the type's own alignment)
template <class T>
struct CacheLines {
    using value_type = T;
    CacheLines() = default;
    template <class U>
    CacheLines(const CacheLines<U>&) {}
    T* allocate(std::size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t(kAlign))); }
    void deallocate(T* p, std::size_t) { ::operator delete(p, std::align_val_t(kAlign)); }
    static constexpr std::size_t kAlign = alignof(T) > 64 ? alignof(T) : 64;
    template <class U>
    bool operator==(const CacheLines<U>&) const { return true; }
};

// The half-edges, indexed by half-edge (twin(h) = h ^ 1), stored as twin pairs
// with their curve: 128 bytes, the two cache lines a fetch of an edge brings
// together, so a conflict test on an edge finds its curve at hand.
class HalfEdges {
public:
    HalfEdge& operator[](std::size_t h) { return pairs_[h >> 1].half[h & 1]; }
    const HalfEdge& operator[](std::size_t h) const { return pairs_[h >> 1].half[h & 1]; }
    Curve& curve(std::size_t h) { return pairs_[h >> 1].curve; }  // of h's pair
    const Curve& curve(std::size_t h) const { return pairs_[h >> 1].curve; }
    std::size_t size() const { return 2 * pairs_.size(); }  // half-edges
    void reserve(std::size_t halves) { pairs_.reserve(halves / 2); }
    int add_pair() {
        pairs_.emplace_back();
        return int(size()) - 2;
    }

private:
    struct alignas(128) Pair {
        HalfEdge half[2];
        Curve curve;
    };
    static_assert(sizeof(Pair) == 128);
    std::vector<Pair, CacheLines<Pair>> pairs_;
};
static_assert(sizeof(Vertex) == 64 && sizeof(HalfEdge) == 32 && sizeof(Curve) == 64);
struct Face {
    int site = -1, edge = -1;     // edge -1: vanished
    std::int8_t kind = SK_POINT;  // the site's kind (at hand where the face is)
};

[[noreturn]] void internal(const std::string& what);

inline Vec2 perp(Vec2 v) { return {-v.y, v.x}; }
inline double length(Vec2 v) { return std::sqrt(v.x * v.x + v.y * v.y); }
inline double param_of(const Curve& c, Vec2 x) { return dot(x - c.o, c.d); }

// Turn of a -> b around p, with directions closer than kCollinearRad to opposite
// counted as collinear (see curves.cpp); coord_eps is the input's own position
// uncertainty.
constexpr double kCollinearRad = 1e-7;
int orient_tol(Vec2 p, Vec2 a, Vec2 b, double coord_eps);

// Distance to a site; an open segment only sees points over its interior (INF beyond).
double site_distance(const Site& s, Vec2 x);
// Sign of (distance to site s)^2 - clearance^2 at parameter u of curve c (no
// cancellation at tangencies); a segment's slab widened by slab_tol.
double conflict_sign(const Curve& c, const Site& s, double u, double slab_tol = 0);
// Parameters in (lo, hi) where the conflict with s can change along c (appended to out).
void conflict_breaks(const Curve& c, const Site& s, double lo, double hi, std::vector<double>& out);

// ---- input checks (input.cpp)
struct SegRec {
    Vec2 l, r;  // lexicographic left and right end
    int id;     // input index
};
inline bool lex_less(Vec2 a, Vec2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); }
// NaN/inf coordinates and zero-length segments
void check_finite(const double* pts, std::size_t np, const double* segs, std::size_t ns);
// segments that meet other than at a shared end point, isolated points (lone:
// position, input index) on a segment, end points within tol of another's interior
void check_segments(const std::vector<SegRec>& segs, const std::vector<std::pair<Vec2, int>>& lone, double tol);

class Builder {
public:
    Builder(const BuildOptions& options, double scale, double coord_eps)
        : opt(options), scale(scale), coord_eps(coord_eps) {}

    // ---- the diagram being built
    std::vector<Site> sites;      // 3 far sites, the distinct points, the segments
    std::vector<std::vector<int>> segments_at;  // per point site: the segments inserted at it, counter-clockwise
    std::vector<Vertex, CacheLines<Vertex>> verts;
    HalfEdges edges;  // twin(h) = h ^ 1; edges.curve(h): the pair's curve
    std::vector<Face> faces;
    std::vector<int> free_verts, free_pairs;
    int vertex_at_infinity = -1;
    int last_point = 0;  // the point site inserted last: where the next walk starts

    // ---- per-insertion marks: a mark holds when it equals `epoch` (one per insertion)
    unsigned epoch = 0;
    // (the vertices' and edges' marks are in Vertex and HalfEdge)
    std::vector<unsigned> face_mark;         // per face: face_runs is this insertion's
    std::vector<int> face_runs;              // per face: region vertices on it (point insertion)

    // ---- the insertion in progress
    struct EndPin {  // an end point of the segment being inserted
        int site = -1, vertex = -1;
        bool fresh = false;   // no segment at this point yet (its vertex is made now)
        bool active = false;  // a segment is being inserted
        bool joined = false;  // the conflict region reaches it
    };
    int current_site = -1;
    bool segment_mode = false;
    EndPin pins[2];
    int vanish_face[2] = {-1, -1};  // end point faces that vanish whole (collinear continuation)
    double relax_now = 0;           // > 0 while growing with relaxed conflict tests
    std::vector<int> region;        // the conflict region's vertices, in the order they joined
    std::vector<int> splits;        // temporary split vertices of this insertion
    std::vector<std::pair<double, int>> seeds;  // (margin, vertex) candidates to start the region
    std::vector<std::pair<double, int>> queue;  // the growth queue (a min-heap of (margin, vertex))
    const char* reject_reason = "";             // why the last try_add refused its vertex

    // ---- scratch of the steps (kept to avoid reallocation)
    std::vector<double> roots, breaks;
    std::vector<int> removed, cuts, new_edges, exits;
    std::vector<std::pair<int, double>> cut_params;
    struct Gap {
        int face, exit, entry, via;  // via: a pinned end point the new edges pass through, or -1
    };
    std::vector<Gap> gaps;
    std::vector<std::pair<int, const char*>> rejected;  // validate: vertices refused with a negative margin

    // ---- options and counters
    const BuildOptions& opt;
    double scale = 1;      // the drawing's extent
    double coord_eps = 0;  // the input's position uncertainty (see orient_tol)
    BuildStats stats;

    // ---- topology basics
    int dest(int h) const { return edges[h ^ 1].origin; }
    int ccw_out(int h) const { return edges[h].prev ^ 1; }  // next half-edge out of the same origin, ccw
    bool edge_in_conflict(int h) const { return edges[h | 1].mark == epoch; }
    void mark_in_conflict(int h) { edges[h | 1].mark = epoch; }
    bool pair_removed(int h) const { return edges[h & ~1].mark == epoch; }
    void mark_removed(int h) { edges[h & ~1].mark = epoch; }
    bool in_region(int v) const { return verts[v].region_epoch == epoch; }
    bool dest_in_region(int h) const { return edges[h].to_region == epoch; }  // in_region(dest(h))
    void join_region(int v);
    int turn(Vec2 p, Vec2 a, Vec2 b) const { return orient_tol(p, a, b, coord_eps); }
    bool is_endpoint_of(int pt, const Site& seg) const { return seg.pa == pt || seg.pb == pt; }
    Vec2 other_end(int seg, int pt) const { return sites[seg].pa == pt ? sites[seg].b : sites[seg].a; }
    int pin_index(int v) const;  // which joined-or-not old end point pin v is, or -1
    bool tracing() const { return opt.log && opt.trace_site == current_site; }
    void note(const char* fmt, ...) const;  // appends to opt.log (printf format)

    void reserve(std::size_t n_points, std::size_t n_segments);
    int new_vertex(Vec2 p, double clearance, std::int8_t kind);
    int new_pair();
    int new_face(int site);

    // curves.cpp
    Curve make_curve(int ti, int si, Vec2 hint) const;
    double solve_on_edge(int h, const Site& s);

    // conflict.cpp
    double margin(int v, const Site& s);
    double margin_relaxed(int v, const Site& s, double tol);
    double edge_gap(int h, const Site& s);
    int split_edge(int h, double u, std::int8_t kind);
    void unsplit(int x);
    bool try_add(int v);
    void grow(int si);
    void grow_from(std::size_t first, double relax = 0);

    // insertion.cpp
    void init(Vec2 center, double radius);
    void insert_point(int si);
    void insert_segment(int si);
    void split_apexes();

    // build.cpp
    Diagram output() const;

    // diagnostics.cpp
    void validate(const char* when, int si) const;
    void trace_seeds() const;
    void trace_end_point(int k, Vec2 p, Vec2 end_s, bool le180, std::size_t n_conflict) const;
    void trace_pins() const;
    void trace_faces_around(int v) const;
    void note_rejected();

private:
    // conflict.cpp
    void touch_face(int f);
    bool vanish_ok(int f) const;
    bool vanishing(int f) const { return f >= 0 && (f == vanish_face[0] || f == vanish_face[1]); }
    bool face_all_in(int f, int v) const;
    bool reject(int v, const char* why);
    void count_links(int v, int& tree, int (&pin)[2]) const;
    bool try_add_point(int v);
    bool face_runs_ok(int v, bool& full_ok);
    bool pin_runs_ok(int v, const int (&pin)[2], bool& full_ok);
    void split_partial_edges(int v, const Site& s);
    bool try_add_segment(int v);
    void accept(int v, const int (&pin)[2]);
    void queue_push(double m, int v);
    void prefetch_edges_at(int h) const;
    void prefetch_neighbours(int v) const;
    std::pair<double, int> queue_pop();
    template <class Push>
    void drain(Push& push_neighbours);

    // curves.cpp
    Curve point_segment_curve(int pi, const Site& g, Vec2 hint) const;
    Curve segment_segment_curve(const Site& t, const Site& s, Vec2 hint) const;

    // insertion.cpp
    int walk_nearest(Vec2 q, int start);
    bool ccw_less(Vec2 p, Vec2 u, Vec2 v) const;
    int seed_at_end_point(int k, int si);
    void seed_end_point_edges(int k, int si, int pos);
    void seed_vanishing_face(int k, int si);
    void join_pins(int si);
    void collect_cuts();
    void place_cut_vertices(const Site& s);
    void find_gaps();
    void choose_fresh_gaps(int si, int (&fresh_gap)[2]) const;
    void close_gap(const Gap& g, int fn, int si, int fresh_k);
    void link_new_face(int si, int fn);
    void retire_region();
    void rebuild(int si);
};

}  // namespace intaglio::voronoi::build
