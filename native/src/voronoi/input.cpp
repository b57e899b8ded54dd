// Input checks: finite coordinates, segments of nonzero length that do not
// cross, overlap or touch another segment's interior, and isolated points off
// every segment's interior. Errors name the elements (InputError).
#include <algorithm>
#include <cmath>
#include <iterator>
#include <set>

#include "common/errors.hpp"
#include "voronoi/builder.hpp"

namespace intaglio::voronoi::build {

void check_finite(const double* pts, std::size_t np, const double* segs, std::size_t ns) {
    for (std::size_t i = 0; i < np; ++i)
        if (!std::isfinite(pts[2 * i]) || !std::isfinite(pts[2 * i + 1]))
            throw InputError("point " + std::to_string(i) + " is not finite");
    for (std::size_t i = 0; i < ns; ++i)
        for (int k = 0; k < 4; ++k)
            if (!std::isfinite(segs[4 * i + k])) throw InputError("segment " + std::to_string(i) + " is not finite");
    for (std::size_t i = 0; i < ns; ++i)
        if (segs[4 * i] == segs[4 * i + 2] && segs[4 * i + 1] == segs[4 * i + 3])
            throw InputError("segment " + std::to_string(i) + " has zero length");
}

namespace {

[[noreturn]] void crossing(int a, int b) {
    int lo = std::min(a, b), hi = std::max(a, b);
    throw InputError("segment " + std::to_string(lo) + " crosses segment " + std::to_string(hi));
}

// do the closed segments a and b meet anywhere other than a shared end point?
bool bad_pair(const SegRec& a, const SegRec& b) {
    int o1 = orient2d(a.l, a.r, b.l), o2 = orient2d(a.l, a.r, b.r);
    int o3 = orient2d(b.l, b.r, a.l), o4 = orient2d(b.l, b.r, a.r);
    if (o1 == 0 && o2 == 0) {
        // collinear: overlap beyond a single shared point?
        auto key = [&](Vec2 p) { return std::make_pair(p.x, p.y); };
        auto amin = key(a.l), amax = key(a.r), bmin = key(b.l), bmax = key(b.r);
        auto lo = std::max(amin, bmin), hi = std::min(amax, bmax);
        return lo < hi;
    }
    if (o1 * o2 < 0 && o3 * o4 < 0) return true;
    auto on = [](Vec2 p, const SegRec& s) {  // p collinear with s: strictly inside?
        return lex_less(s.l, p) && lex_less(p, s.r);
    };
    if (o1 == 0 && on(b.l, a)) return true;
    if (o2 == 0 && on(b.r, a)) return true;
    if (o3 == 0 && on(a.l, b)) return true;
    if (o4 == 0 && on(a.r, b)) return true;
    return false;
}

// Is p within tol of the interior of s, farther than tol from both its ends?
// (Closer to an end it merges with that end instead.)
bool near_interior(Vec2 p, const SegRec& s, double tol) {
    Vec2 ab = s.r - s.l;
    double len = norm(ab);
    double t = dot(p - s.l, ab) / len;
    if (!(t > tol && t < len - tol)) return false;
    return std::fabs(cross(ab, p - s.l)) / len <= tol;
}

}  // namespace

// Shamos-Hoey sweep: throws on the first pair of segments found that meet other
// than at a shared end point, or on an isolated point inside a segment. An end
// point or isolated point closer than tol to a segment's interior counts as on it:
// the diagram there would be finer than the precision points merge at.
void check_segments(const std::vector<SegRec>& segs, const std::vector<std::pair<Vec2, int>>& lone, double tol) {
    struct Ev {
        Vec2 p;
        int type;  // 0 remove, 1 point, 2 insert
        int id;
    };
    std::vector<Ev> ev;
    ev.reserve(2 * segs.size() + lone.size());
    for (std::size_t i = 0; i < segs.size(); ++i) {
        ev.push_back({segs[i].l, 2, int(i)});
        ev.push_back({segs[i].r, 0, int(i)});
    }
    for (auto& [p, id] : lone) ev.push_back({p, 1, id});
    std::sort(ev.begin(), ev.end(), [](const Ev& a, const Ev& b) {
        if (a.p.x != b.p.x) return a.p.x < b.p.x;
        if (a.p.y != b.p.y) return a.p.y < b.p.y;
        return a.type < b.type;
    });
    // a below b at the current sweep position (both in the status). The status
    // holds the segments themselves (not their numbers), so a comparison reads
    // the tree node it visits and nothing else.
    struct Entry {
        Vec2 l, r;
        int i;  // index in segs
    };
    auto below = [](const Entry& a, const Entry& b) {
        if (a.i == b.i) return false;
        if (!lex_less(b.l, a.l)) {  // a started first (or same point)
            int o = orient2d(a.l, a.r, b.l);
            if (o == 0) o = orient2d(a.l, a.r, b.r);
            if (o == 0) return a.i < b.i;
            return o > 0;
        }
        int o = orient2d(b.l, b.r, a.l);
        if (o == 0) o = orient2d(b.l, b.r, a.r);
        if (o == 0) return a.i < b.i;
        return o < 0;
    };
    using Status = std::set<Entry, decltype(below)>;
    Status status(below);
    std::vector<Status::iterator> where(segs.size(), status.end());
    auto test = [&](int a, int b) {
        if (a == b) return;
        const SegRec& sa = segs[a];
        const SegRec& sb = segs[b];
        if (bad_pair(sa, sb)) crossing(sa.id, sb.id);
        for (int k = 0; k < 2; ++k) {
            const SegRec& x = k ? sa : sb;
            const SegRec& y = k ? sb : sa;
            if (near_interior(x.l, y, tol) || near_interior(x.r, y, tol))
                throw InputError("segment " + std::to_string(x.id) + " has an end point on segment " +
                                 std::to_string(y.id) + " (closer than 1e-12 of the extent to its interior)");
        }
    };
    for (const Ev& e : ev) {
        if (e.type == 2) {
            auto [it, ok] = status.insert(Entry{segs[e.id].l, segs[e.id].r, e.id});
            if (!ok) test(e.id, it->i);
            where[e.id] = it;
            if (it != status.begin()) test(e.id, std::prev(it)->i);
            auto nx = std::next(it);
            if (nx != status.end()) test(e.id, nx->i);
        } else if (e.type == 0) {
            auto it = where[e.id];
            if (it == status.end()) continue;
            auto nx = std::next(it);
            if (it != status.begin() && nx != status.end()) test(std::prev(it)->i, nx->i);
            status.erase(it);
            where[e.id] = status.end();
        } else {
            // an isolated point: the segments right above and below it
            Vec2 p = e.p;
            auto it = std::partition_point(status.begin(), status.end(), [&](const Entry& a) {
                return orient2d(a.l, a.r, p) > 0;  // p above a
            });
            if (it != status.begin()) --it;  // the segment just below, then the ones at and above
            for (int k = 0; k < 3; ++k) {
                if (it == status.end()) break;
                const SegRec& a = segs[it->i];
                if ((orient2d(a.l, a.r, p) == 0 && lex_less(a.l, p) && lex_less(p, a.r)) || near_interior(p, a, tol))
                    throw InputError("point " + std::to_string(e.id) + " lies on segment " + std::to_string(a.id));
                ++it;
            }
        }
    }
}

}  // namespace intaglio::voronoi::build
