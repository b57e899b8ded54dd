// The fiber grid and the weave (see waterline.hpp).
//
// Conventions. Grid nodes are (xs[i], ys[j]). A fiber's interval ends, sorted,
// alternate lo, hi, lo, hi...; a point is inside when an odd number of ends
// are at or before it (lo <= x < hi). A crossing at e belongs to the grid edge
// (c[k], c[k+1]] with c[k] < e <= c[k+1], so the parity of the crossings on an
// edge always equals the change of state between its ends as that fiber sees
// them. Node states come from the X fibers; where a Y fiber disagrees at a
// node (the loop passes within rounding of it) the Y fiber gets a pair of
// ends around the node, which is the same as nudging its nearby end across.
#include "waterline/waterline.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <set>
#include <limits>
#include <string>

#include "common/errors.hpp"
#include "waterline/push_cutter.hpp"

namespace intaglio::waterline {

namespace {

constexpr int kMaxRounds = 8;
constexpr double kNodeNudge = 1e-9;     // mm: markers and clamped crossings sit this far from a node
constexpr double kCancelPair = 1e-7;    // mm: two crossings on one edge closer than this cancel
constexpr std::size_t kMaxFibers = 200000;
constexpr double kSharpTurnCos = 0.9;  // turns sharper than about 25 degrees get a closer look

struct Fibers {
    std::vector<double> coord;                 // sorted
    std::vector<std::vector<double>> ends;     // per fiber: lo0, hi0, lo1, hi1, ...
};

std::vector<std::vector<double>> compute_fibers(const Surface& s, const CutterShape& c, FiberAxis axis,
                                                const std::vector<double>& coords, double z, int threads,
                                                Progress* progress) {
    std::vector<std::vector<double>> out(coords.size());
    parallel_for(coords.size(), 4, threads, progress, [&](std::size_t b, std::size_t e) {
        for (std::size_t k = b; k < e; ++k) {
            auto iv = fiber_intervals(s, c, axis, coords[k], z);
            std::vector<double>& ends = out[k];
            ends.reserve(2 * iv.size());
            for (const Interval& v : iv) {
                ends.push_back(v.lo);
                ends.push_back(v.hi);
            }
        }
    });
    if (progress) progress->throw_if_cancelled();
    return out;
}

void add_fibers(Fibers& f, const Surface& s, const CutterShape& c, FiberAxis axis, const std::vector<double>& add,
                double z, int threads, Progress* progress) {
    if (add.empty()) return;
    auto ends = compute_fibers(s, c, axis, add, z, threads, progress);
    std::vector<double> coord;
    std::vector<std::vector<double>> all;
    coord.reserve(f.coord.size() + add.size());
    all.reserve(coord.capacity());
    std::size_t a = 0, b = 0;
    while (a < f.coord.size() || b < add.size()) {
        if (b >= add.size() || (a < f.coord.size() && f.coord[a] < add[b])) {
            coord.push_back(f.coord[a]);
            all.push_back(std::move(f.ends[a]));
            ++a;
        } else {
            coord.push_back(add[b]);
            all.push_back(std::move(ends[b]));
            ++b;
        }
    }
    f.coord = std::move(coord);
    f.ends = std::move(all);
}

// State (inside = 1) of each coordinate in `at` along a fiber with sorted ends.
void fiber_states(const std::vector<double>& ends, const std::vector<double>& at, std::uint8_t* out,
                  std::size_t stride) {
    std::size_t k = 0;
    for (std::size_t i = 0; i < at.size(); ++i) {
        while (k < ends.size() && ends[k] <= at[i]) ++k;
        out[i * stride] = std::uint8_t(k & 1);
    }
}

struct Crossing {
    std::uint32_t edge;  // index of the grid edge along the fiber: between node edge and edge+1
    double pos;
};

// Crossings of one fiber with its grid edges, at most one per edge: pairs too
// close to matter cancel; edges that still hold several ask for a fiber
// between them (into `requests`) and keep their parity by dropping the
// closest pairs.
std::vector<Crossing> fiber_crossings(const std::vector<double>& ends, const std::vector<double>& nodes,
                                      std::vector<double>& requests, std::size_t& dropped) {
    std::vector<Crossing> out;
    std::size_t k = 0;
    std::vector<double> group;
    while (k < ends.size()) {
        // the edge (nodes[i], nodes[i+1]] holding ends[k]
        auto it = std::lower_bound(nodes.begin(), nodes.end(), ends[k]);
        std::size_t hi = std::size_t(it - nodes.begin());
        if (hi == 0 || hi >= nodes.size()) {  // outside the grid: cannot happen with the margins we use
            ++k;
            continue;
        }
        std::uint32_t edge = std::uint32_t(hi - 1);
        group.clear();
        while (k < ends.size() && ends[k] <= nodes[hi]) group.push_back(ends[k++]);
        if (group.size() > 1) {
            // cancel neighbouring pairs closer than kCancelPair
            std::vector<double> kept;
            for (std::size_t g = 0; g < group.size(); ++g) {
                if (g + 1 < group.size() && group[g + 1] - group[g] < kCancelPair) {
                    ++g;
                    continue;
                }
                kept.push_back(group[g]);
            }
            group.swap(kept);
        }
        if (group.size() > 1) {
            for (std::size_t g = 0; g + 1 < group.size(); ++g) requests.push_back(0.5 * (group[g] + group[g + 1]));
            while (group.size() > 1) {
                std::size_t best = 0;
                for (std::size_t g = 1; g + 1 < group.size(); ++g)
                    if (group[g + 1] - group[g] < group[best + 1] - group[best]) best = g;
                group.erase(group.begin() + std::ptrdiff_t(best), group.begin() + std::ptrdiff_t(best) + 2);
                ++dropped;
            }
        }
        if (group.size() == 1) {
            double lo = nodes[edge], h = nodes[edge + 1];
            double eps = std::fmin(kNodeNudge, 0.25 * (h - lo));
            out.push_back({edge, std::clamp(group[0], lo + eps, h - eps)});
        }
    }
    return out;
}

const Crossing* find_crossing(const std::vector<Crossing>& v, std::uint32_t edge) {
    auto it = std::lower_bound(v.begin(), v.end(), edge, [](const Crossing& c, std::uint32_t e) { return c.edge < e; });
    if (it != v.end() && it->edge == edge) return &*it;
    return nullptr;
}

struct Segment {
    std::uint64_t from, to;
    Vec2 p;  // position of `from`
};

struct Weave {
    std::vector<std::vector<Vec2>> loops;
    std::vector<std::vector<std::uint64_t>> loop_keys;
    std::vector<double> new_xs, new_ys;
    std::size_t disagreements = 0, dropped = 0, broken = 0;
};

Weave weave(const Fibers& rows, const Fibers& cols) {
    Weave w;
    const std::vector<double>& xs = cols.coord;
    const std::vector<double>& ys = rows.coord;
    const std::size_t nx = xs.size(), ny = ys.size();
    std::vector<std::uint8_t> state(nx * ny);
    for (std::size_t j = 0; j < ny; ++j) fiber_states(rows.ends[j], xs, &state[j * nx], 1);
    auto S = [&](std::size_t i, std::size_t j) { return state[j * nx + i]; };

    std::vector<std::vector<Crossing>> rx(ny), cx(nx);
    for (std::size_t j = 0; j < ny; ++j) rx[j] = fiber_crossings(rows.ends[j], xs, w.new_xs, w.dropped);
    std::vector<std::uint8_t> col_state(ny);
    for (std::size_t i = 0; i < nx; ++i) {
        const std::vector<double>* ends = &cols.ends[i];
        fiber_states(*ends, ys, col_state.data(), 1);
        std::vector<double> fixed;
        for (std::size_t j = 0; j < ny; ++j) {
            if (col_state[j] == S(i, j)) continue;
            if (fixed.empty()) fixed = *ends;
            double below = j > 0 ? ys[j] - ys[j - 1] : 1.0, above = j + 1 < ny ? ys[j + 1] - ys[j] : 1.0;
            double eps = std::fmin(kNodeNudge, 0.25 * std::fmin(below, above));
            fixed.push_back(ys[j] - eps);
            fixed.push_back(ys[j] + eps);
            ++w.disagreements;
        }
        if (!fixed.empty()) {
            std::sort(fixed.begin(), fixed.end());
            ends = &fixed;
        }
        cx[i] = fiber_crossings(*ends, ys, w.new_ys, w.dropped);
    }

    // Cells next to a crossing.
    std::vector<std::uint64_t> cells;
    for (std::size_t j = 0; j < ny; ++j)
        for (const Crossing& c : rx[j]) {
            if (j > 0) cells.push_back(std::uint64_t(j - 1) * nx + c.edge);
            if (j + 1 < ny) cells.push_back(std::uint64_t(j) * nx + c.edge);
        }
    for (std::size_t i = 0; i < nx; ++i)
        for (const Crossing& c : cx[i]) {
            if (i > 0) cells.push_back(std::uint64_t(c.edge) * nx + (i - 1));
            if (i + 1 < nx) cells.push_back(std::uint64_t(c.edge) * nx + i);
        }
    std::sort(cells.begin(), cells.end());
    cells.erase(std::unique(cells.begin(), cells.end()), cells.end());

    auto row_key = [&](std::size_t j, std::size_t i) { return (std::uint64_t(j) * nx + i) * 2; };
    auto col_key = [&](std::size_t i, std::size_t j) { return (std::uint64_t(i) * ny + j) * 2 + 1; };

    std::vector<Segment> segs;
    for (std::uint64_t cell : cells) {
        std::size_t i = std::size_t(cell % nx), j = std::size_t(cell / nx);
        if (i + 1 >= nx || j + 1 >= ny) continue;
        std::uint8_t corner[4] = {S(i, j), S(i + 1, j), S(i + 1, j + 1), S(i, j + 1)};
        const Crossing* cr[4] = {find_crossing(rx[j], std::uint32_t(i)), find_crossing(cx[i + 1], std::uint32_t(j)),
                                 find_crossing(rx[j + 1], std::uint32_t(i)), find_crossing(cx[i], std::uint32_t(j))};
        std::uint64_t key[4] = {row_key(j, i), col_key(i + 1, j), row_key(j + 1, i), col_key(i, j)};
        Vec2 pos[4];
        if (cr[0]) pos[0] = {cr[0]->pos, ys[j]};
        if (cr[1]) pos[1] = {xs[i + 1], cr[1]->pos};
        if (cr[2]) pos[2] = {cr[2]->pos, ys[j + 1]};
        if (cr[3]) pos[3] = {xs[i], cr[3]->pos};
        int present = 0;
        for (int k = 0; k < 4; ++k) present += cr[k] != nullptr;
        if (present == 4 && (w.new_xs.size() < kMaxFibers)) {
            // a saddle: ask for a finer look at it
            w.new_xs.push_back(0.5 * (xs[i] + xs[i + 1]));
            w.new_ys.push_back(0.5 * (ys[j] + ys[j + 1]));
        }
        for (int k = 0; k < 4; ++k) {
            if (!cr[k]) continue;
            bool exit = corner[k] == 1 && corner[(k + 1) % 4] == 0;
            if (!exit) continue;
            // join the exit to the next crossing counter-clockwise (an entry):
            // in a saddle this keeps the inside connected through the cell.
            for (int s = 1; s < 4; ++s) {
                int m = (k + s) % 4;
                if (cr[m]) {
                    segs.push_back({key[k], key[m], pos[k]});
                    break;
                }
            }
        }
    }
    std::sort(segs.begin(), segs.end(), [](const Segment& a, const Segment& b) { return a.from < b.from; });
    std::vector<std::uint8_t> used(segs.size(), 0);
    auto find_seg = [&](std::uint64_t from) -> std::ptrdiff_t {
        auto it = std::lower_bound(segs.begin(), segs.end(), from,
                                   [](const Segment& s, std::uint64_t f) { return s.from < f; });
        if (it == segs.end() || it->from != from) return -1;
        return it - segs.begin();
    };
    for (std::size_t s0 = 0; s0 < segs.size(); ++s0) {
        if (used[s0]) continue;
        std::vector<Vec2> loop;
        std::vector<std::uint64_t> keys;
        std::ptrdiff_t s = std::ptrdiff_t(s0);
        bool closed = false;
        while (s >= 0 && !used[std::size_t(s)]) {
            used[std::size_t(s)] = 1;
            loop.push_back(segs[std::size_t(s)].p);
            keys.push_back(segs[std::size_t(s)].from);
            std::uint64_t to = segs[std::size_t(s)].to;
            if (to == segs[s0].from) {
                closed = true;
                break;
            }
            s = find_seg(to);
        }
        if (closed && loop.size() >= 3) {
            w.loops.push_back(std::move(loop));
            w.loop_keys.push_back(std::move(keys));
        } else {
            ++w.broken;  // cannot happen when every crossing has one way in and one way out
        }
    }
    return w;
}

// Fibers asked for by the chord-error test: where a loop point lies farther
// than the tolerance (times 4: the chord over two steps) from the chord of its
// neighbours, or the loop turns sharply beside a chord longer than the finest
// spacing, split the cells around it.
void chord_requests(const Weave& w, const Fibers& rows, const Fibers& cols, double tolerance, double min_gap,
                    std::vector<double>& new_xs, std::vector<double>& new_ys) {
    const std::vector<double>& xs = cols.coord;
    const std::vector<double>& ys = rows.coord;
    const std::size_t nx = xs.size(), ny = ys.size();
    for (std::size_t l = 0; l < w.loops.size(); ++l) {
        const auto& L = w.loops[l];
        const std::size_t n = L.size();
        for (std::size_t k = 0; k < n; ++k) {
            Vec2 a = L[(k + n - 1) % n], p = L[k], b = L[(k + 1) % n];
            Vec2 ab = b - a;
            double len = norm(ab);
            double dev = len > 0 ? std::fabs(cross(ab, p - a)) / len : norm(p - a);
            // A sharp turn next to a long chord: a corner or a spike may hide in
            // the cell the chord crosses, where no fiber looks.
            Vec2 u = p - a, v = b - p;
            double lu = norm(u), lv = norm(v);
            bool sharp = std::fmin(lu, lv) > 0.25 * min_gap && dot(u, v) < kSharpTurnCos * lu * lv &&
                         std::fmax(lu, lv) > 2 * min_gap;
            if (dev <= 4 * tolerance && !sharp) continue;
            std::uint64_t key = w.loop_keys[l][k];
            std::uint64_t id = key / 2;
            if ((key & 1) == 0) {  // on X fiber j, edge i
                std::size_t j = std::size_t(id / nx), i = std::size_t(id % nx);
                new_xs.push_back(0.5 * (xs[i] + xs[i + 1]));
                if (j > 0) new_ys.push_back(0.5 * (ys[j - 1] + ys[j]));
                if (j + 1 < ny) new_ys.push_back(0.5 * (ys[j] + ys[j + 1]));
            } else {  // on Y fiber i, edge j
                std::size_t i = std::size_t(id / ny), j = std::size_t(id % ny);
                new_ys.push_back(0.5 * (ys[j] + ys[j + 1]));
                if (i > 0) new_xs.push_back(0.5 * (xs[i - 1] + xs[i]));
                if (i + 1 < nx) new_xs.push_back(0.5 * (xs[i] + xs[i + 1]));
            }
        }
    }
}

// Fibers asked for by the mid-chord test: the loop between two neighbouring
// points is a straight chord across a cell, and the contour may bulge or
// notch away from it in the middle of the cell, where no fiber looks. A short
// fiber through the chord's midpoint, across the chord, finds the contour
// there; where it is farther than the tolerance from the chord, a row and a
// column through the midpoint are asked for.
// Chords found within tolerance in an earlier round (their ends did not move)
// are not looked at again.
using ChordKey = std::array<std::uint64_t, 4>;

ChordKey chord_key(Vec2 a, Vec2 b) {
    ChordKey k;
    std::memcpy(&k[0], &a.x, 8);
    std::memcpy(&k[1], &a.y, 8);
    std::memcpy(&k[2], &b.x, 8);
    std::memcpy(&k[3], &b.y, 8);
    return k;
}

void midchord_requests(const Weave& w, const Surface& surface, const CutterShape& cutter, double z, double tolerance,
                       double min_gap, int threads, Progress* progress, std::vector<double>& new_xs,
                       std::vector<double>& new_ys, std::set<ChordKey>& checked) {
    struct Chord {
        Vec2 a, b;
    };
    std::vector<Chord> chords;
    for (const auto& L : w.loops)
        for (std::size_t k = 0; k < L.size(); ++k) {
            Vec2 a = L[k], b = L[(k + 1) % L.size()];
            if (norm(b - a) > 2 * min_gap && !checked.count(chord_key(a, b))) chords.push_back({a, b});
        }
    std::vector<std::uint8_t> off(chords.size(), 0);
    parallel_for(chords.size(), 64, threads, nullptr,
                 [&](std::size_t begin, std::size_t end) {
                     for (std::size_t k = begin; k < end; ++k) {
                         if (progress && progress->cancelled()) return;
                         Vec2 a = chords[k].a, b = chords[k].b;
                         Vec2 d = b - a;
                         double len = norm(d);
                         Vec2 u = d / len;
                         Vec2 m = (a + b) * 0.5;
                         // a fiber across the chord: along X when the chord runs more along Y
                         bool along_x = std::fabs(u.y) >= std::fabs(u.x);
                         double at = along_x ? m.x : m.y;
                         double across = along_x ? std::fabs(u.y) : std::fabs(u.x);
                         double reach = 0.5 * len;  // look this far along the fiber either way
                         auto iv = fiber_intervals_window(surface, cutter, along_x ? FiberAxis::X : FiberAxis::Y,
                                                          along_x ? m.y : m.x, z, at - reach, at + reach);
                         double best = INFINITY;
                         for (const Interval& v : iv) {
                             best = std::fmin(best, std::fabs(v.lo - at));
                             best = std::fmin(best, std::fabs(v.hi - at));
                         }
                         if (best * across > tolerance) off[k] = 1;
                     }
                 });
    if (progress) progress->throw_if_cancelled();
    for (std::size_t k = 0; k < chords.size(); ++k) {
        if (!off[k]) {
            checked.insert(chord_key(chords[k].a, chords[k].b));
            continue;
        }
        Vec2 m = (chords[k].a + chords[k].b) * 0.5;
        new_xs.push_back(m.x);
        new_ys.push_back(m.y);
    }
}

// Sorted, unique requests that keep at least min_gap from existing fibers.
std::vector<double> filter_requests(std::vector<double> req, const std::vector<double>& have, double min_gap) {
    std::sort(req.begin(), req.end());
    std::vector<double> out;
    for (double r : req) {
        if (!std::isfinite(r)) continue;
        if (!out.empty() && r - out.back() < min_gap) continue;
        auto it = std::lower_bound(have.begin(), have.end(), r);
        if (it != have.end() && *it - r < min_gap) continue;
        if (it != have.begin() && r - *(it - 1) < min_gap) continue;
        out.push_back(r);
    }
    return out;
}

}  // namespace

std::vector<std::vector<Vec2>> waterline_loops(const Surface& surface, const CutterShape& cutter, double z,
                                               double sampling, double tolerance, int threads, Progress* progress,
                                               WaterlineStats* stats) {
    if (!std::isfinite(z)) throw InputError("waterline: z must be a finite height in mm, got " + num(z));
    if (!std::isfinite(sampling) || sampling <= 0)
        throw InputError("waterline: sampling must be a positive number of mm, got " + num(sampling));
    if (!std::isfinite(tolerance) || tolerance <= 0)
        throw InputError("waterline: tolerance must be a positive number of mm, got " + num(tolerance));
    if (surface.triangles().empty()) throw InputError("waterline: the surface has no usable triangles");

    // The footprint of the triangles that reach above z, grown by the cutter
    // radius and a margin so the grid border is outside every loop.
    Box3 box;
    for (const Triangle& t : surface.triangles())
        if (std::fmax(t.p[0].z, std::fmax(t.p[1].z, t.p[2].z)) > z) box.add(t.bounds());
    std::vector<std::vector<Vec2>> none;
    if (stats) *stats = WaterlineStats{};
    if (box.empty()) return none;
    const double margin = cutter.radius + sampling;
    auto axis_coords = [&](double lo, double hi, const char* name) {
        double width = (hi - lo) + 2 * margin;
        double cells = std::ceil(width / sampling);
        if (cells + 1 > double(kMaxFibers))
            throw InputError(std::string("waterline: sampling ") + num(sampling) + " mm needs " + num(cells + 1) +
                             " fibers along " + name + " (more than " + std::to_string(kMaxFibers) + ")");
        std::size_t n = std::size_t(cells) + 1;
        double start = 0.5 * (lo + hi) - 0.5 * double(n - 1) * sampling;
        std::vector<double> c(n);
        for (std::size_t k = 0; k < n; ++k) c[k] = start + double(k) * sampling;
        return c;
    };
    Fibers rows, cols;
    rows.coord = axis_coords(box.lo.y, box.hi.y, "Y");
    cols.coord = axis_coords(box.lo.x, box.hi.x, "X");
    if (progress) progress->set_total(2 * (rows.coord.size() + cols.coord.size()));
    rows.ends = compute_fibers(surface, cutter, FiberAxis::X, rows.coord, z, threads, progress);
    cols.ends = compute_fibers(surface, cutter, FiberAxis::Y, cols.coord, z, threads, progress);

    const double min_gap = std::fmax(tolerance, sampling / 64);
    std::size_t done = rows.coord.size() + cols.coord.size();
    std::set<ChordKey> checked_chords;
    for (int round = 0;; ++round) {
        Weave w = weave(rows, cols);
        chord_requests(w, rows, cols, tolerance, min_gap, w.new_xs, w.new_ys);
        if (round < kMaxRounds)
            midchord_requests(w, surface, cutter, z, tolerance, min_gap, threads, progress, w.new_xs, w.new_ys,
                              checked_chords);
        std::vector<double> add_x = filter_requests(std::move(w.new_xs), cols.coord, min_gap);
        std::vector<double> add_y = filter_requests(std::move(w.new_ys), rows.coord, min_gap);
        if (round >= kMaxRounds || (add_x.empty() && add_y.empty()) ||
            cols.coord.size() + add_x.size() > kMaxFibers || rows.coord.size() + add_y.size() > kMaxFibers) {
            if (stats) {
                stats->x_fibers = rows.coord.size();
                stats->y_fibers = cols.coord.size();
                stats->rounds = round;
                stats->node_disagreements = w.disagreements;
                stats->dropped_pairs = w.dropped;
                stats->broken_chains = w.broken;
            }
            return std::move(w.loops);
        }
        done += add_x.size() + add_y.size();
        if (progress) progress->set_total(std::max<std::size_t>(2 * done, 2 * (rows.coord.size() + cols.coord.size())));
        add_fibers(cols, surface, cutter, FiberAxis::Y, add_x, z, threads, progress);
        add_fibers(rows, surface, cutter, FiberAxis::X, add_y, z, threads, progress);
    }
}

}  // namespace intaglio::waterline
