#include "simulation/stock.hpp"

#include <algorithm>
#include <cmath>
#include <atomic>
#include <cstdio>
#include <string>

#include "common/errors.hpp"

namespace intaglio {
namespace {

const char* axis_name(int a) { return a == 0 ? "x" : (a == 1 ? "y" : "z"); }

double comp(const Vec3& v, int a) { return a == 0 ? v.x : (a == 1 ? v.y : v.z); }

constexpr double kSqrt3 = 1.7320508075688772;
// Culling by a bound on a move's distance keeps this much (mm) in hand for rounding.
constexpr double kCullSlack = 1e-9;
constexpr std::size_t kMaxBricks = std::size_t(1) << 24;  // 16M bricks = 8.6G corners

}  // namespace

Stock::Stock(Vec3 lo, Vec3 hi, double resolution) : lo_(lo), hi_(hi), h_(resolution) {
    if (!is_finite(lo)) throw InputError("stock min corner is not finite");
    if (!is_finite(hi)) throw InputError("stock max corner is not finite");
    for (int a = 0; a < 3; ++a) {
        if (!(comp(hi, a) > comp(lo, a)))
            throw InputError(std::string("stock max ") + axis_name(a) + " (" + num(comp(hi, a)) +
                             ") must be greater than its min (" + num(comp(lo, a)) + ")");
    }
    if (!std::isfinite(resolution) || resolution <= 0)
        throw InputError("stock resolution must be a positive number of mm, got " + num(resolution));
    for (int a = 0; a < 3; ++a)
        if (comp(hi, a) - comp(lo, a) < resolution)
            throw InputError(std::string("stock is only ") + num(comp(hi, a) - comp(lo, a)) + " mm in " + axis_name(a) +
                             ", less than one cell of " + num(resolution) + " mm; use a finer resolution");
    band_ = 2.0 * h_;
    // Corners start 2.5 cells outside the stock (half a cell off so the stock faces
    // do not fall on grid planes) and end at least 2.5 cells beyond it.
    origin_ = lo - Vec3{2.5 * h_, 2.5 * h_, 2.5 * h_};
    std::size_t total = 1;
    for (int a = 0; a < 3; ++a) {
        double need = std::ceil((comp(hi, a) - comp(lo, a)) / h_ + 5.0) + 1.0;
        double bricks = std::ceil(need / kBrick);
        if (bricks * kBrick > 2e9) throw InputError("stock is too large for resolution " + num(resolution));
        nb_[a] = int(bricks);
        nc_[a] = nb_[a] * kBrick;
        total *= std::size_t(nb_[a]);
        if (total > kMaxBricks)
            throw InputError("stock " + num(comp(hi, 0) - comp(lo, 0)) + " x " + num(comp(hi, 1) - comp(lo, 1)) +
                             " x " + num(comp(hi, 2) - comp(lo, 2)) + " mm at resolution " + num(resolution) +
                             " mm needs too many cells; use a coarser resolution");
    }
    bricks_.resize(total);
    air_.assign(total, 0);
    parallel_for(total, 64, 0, nullptr, [&](std::size_t begin, std::size_t end) {
        for (std::size_t b = begin; b < end; ++b) {
            int bi = int(b % std::size_t(nb_[0]));
            int bj = int((b / std::size_t(nb_[0])) % std::size_t(nb_[1]));
            int bk = int(b / (std::size_t(nb_[0]) * std::size_t(nb_[1])));
            Vec3 c = corner_position(bi * kBrick, bj * kBrick, bk * kBrick) + Vec3{3.5, 3.5, 3.5} * h_;
            double hd = 3.5 * kSqrt3 * h_;
            double f = box_distance(lo_, hi_, c, nullptr);
            if (f > hd + band_) { air_[b] = 1; continue; }
            if (f < -(hd + band_)) { air_[b] = 0; continue; }
            std::unique_ptr<Brick> br(new Brick);  // every value is set below
            // box_distance at each corner, from the per-axis distances to the faces
            // (the same operations, so the same bits)
            const Vec3 bc = (lo_ + hi_) * 0.5, bh = (hi_ - lo_) * 0.5;
            double dx[kBrick], dy[kBrick], dz[kBrick];
            for (int q = 0; q < kBrick; ++q) {
                Vec3 p = corner_position(bi * kBrick + q, bj * kBrick + q, bk * kBrick + q);
                dx[q] = std::fabs(p.x - bc.x) - bh.x;
                dy[q] = std::fabs(p.y - bc.y) - bh.y;
                dz[q] = std::fabs(p.z - bc.z) - bh.z;
            }
            for (int k = 0; k < kBrick; ++k)
                for (int j = 0; j < kBrick; ++j)
                    for (int i = 0; i < kBrick; ++i) {
                        double v;
                        if (dx[i] > 0 || dy[j] > 0 || dz[k] > 0) {
                            double o0 = std::max(dx[i], 0.0), o1 = std::max(dy[j], 0.0), o2 = std::max(dz[k], 0.0);
                            v = root(o0 * o0 + o1 * o1 + o2 * o2);
                        } else {
                            v = std::max(dx[i], std::max(dy[j], dz[k]));
                        }
                        br->value[local(i, j, k)] = float(std::clamp(v, -band_, band_));
                        br->prim[local(i, j, k)] = -1;
                    }
            for (int k = 0; k < kBrick; k += 2)
                for (int j = 0; j < kBrick; j += 2)
                    for (int i = 0; i < kBrick; i += 2) note_air_2(*br, i, j, k);
            bricks_[b] = std::move(br);
            collapse_if_uniform(b);
        }
    });
}

bool Stock::collapse_if_uniform(std::size_t b) {
    Brick* br = bricks_[b].get();
    if (!br) return true;
    float first = br->value[0];
    if (first != float(band_) && first != float(-band_)) return false;
    for (int l = 1; l < kBrickCorners; ++l)
        if (br->value[l] != first) return false;
    air_[b] = first > 0 ? 1 : 0;
    bricks_[b].reset();
    return true;
}

std::size_t Stock::stored_brick_count() const {
    std::size_t n = 0;
    for (const auto& b : bricks_) n += b ? 1 : 0;
    return n;
}

std::size_t Stock::memory_bytes() const {
    return stored_brick_count() * sizeof(Brick) + bricks_.size() * (sizeof(void*) + 1) + moves_.size() * sizeof(Move);
}

double Stock::primitive_field(std::int32_t prim, Vec3 p, Vec3* grad) const {
    if (prim < 0) return box_distance(lo_, hi_, p, grad);
    const Move& m = moves_[std::size_t(prim)];
    double d = cutters_[m.cutter].sweep_distance(m.a, m.b, p, INFINITY, grad);
    if (grad) *grad = -*grad;
    return -d;
}

namespace {

// The air_mask bits of a block of `size` corners (2, 4 or 8) starting at (i0, j0, k0).
std::uint64_t block_bits(int i0, int j0, int k0, int size) {
    if (size >= 8) return ~std::uint64_t(0);
    const int shift = i0 / 2 + 4 * (j0 / 2) + 16 * (k0 / 2);
    // size 4: the 2 x 2 x 2 bits at x, y, z in {0, 1}: 0, 1, 4, 5, 16, 17, 20, 21
    return (size == 4 ? std::uint64_t(0x330033) : std::uint64_t(1)) << shift;
}

// A ball's sweep distance at p, the same bits as ball(p), and the L1 norm of
// its gradient there (sqrt(3) inside the half-strip).
double ball_value_slope(const BallSweep& ball, Vec3 p, double& slope) {
    Vec3 c = p - ball.base;
    double gx, gy, gz, dist;
    if (ball.vertical) {
        Vec3 diff{c.x, c.y, c.z - (c.z > ball.zlow ? c.z : ball.zlow)};
        dist = root(diff.x * diff.x + diff.y * diff.y + diff.z * diff.z);
        gx = diff.x; gy = diff.y; gz = diff.z;
    } else {
        double s = c.x * ball.hx + c.y * ball.hy;
        double dn = -c.x * ball.hy + c.y * ball.hx;
        double zp = c.z;
        double cs = s, cz = zp;
        if (!(s >= 0 && s <= ball.L && zp * ball.L >= s * ball.v.z)) {
            double tau = (s * ball.L + zp * ball.v.z) * ball.inv_len2;
            tau = tau < 0 ? 0 : (tau > 1 ? 1 : tau);
            cs = tau * ball.L;
            cz = tau * ball.v.z;
            double best = (s - cs) * (s - cs) + (zp - cz) * (zp - cz);
            if (s < 0) {
                double lz = zp > 0 ? zp : 0.0;
                double dl = s * s + (zp - lz) * (zp - lz);
                if (dl < best) { cs = 0; cz = lz; }
            } else if (s > ball.L) {
                double rz = zp > ball.v.z ? zp : ball.v.z;
                double dr = (s - ball.L) * (s - ball.L) + (zp - rz) * (zp - rz);
                if (dr < best) { cs = ball.L; cz = rz; }
            }
        }
        double ds = s - cs, dz = zp - cz;
        dist = root(dn * dn + (ds * ds + dz * dz));
        gx = ds * ball.hx - dn * ball.hy;
        gy = ds * ball.hy + dn * ball.hx;
        gz = dz;
    }
    slope = dist > 0 ? (std::fabs(gx) + std::fabs(gy) + std::fabs(gz)) / dist : kSqrt3;
    return dist - ball.R;
}

}  // namespace

void Stock::fill_air(Brick& br, int i0, int j0, int k0, int size, std::uint32_t mi) const {
    const float air = float(band_);
    for (int k = k0; k < k0 + size; ++k)
        for (int j = j0; j < j0 + size; ++j)
            for (int i = i0; i < i0 + size; ++i) {
                int l = local(i, j, k);
                if (br.value[l] != air) {
                    br.value[l] = air;
                    br.prim[l] = std::int32_t(mi);
                }
            }
    br.air_mask |= block_bits(i0, j0, k0, size);
}

// The largest negated value of the 4 x 4 x 4 corners at (i0, j0, k0): a move
// that comes no nearer than that to any of them changes none. need2[c]: the
// same of its eight 2 x 2 x 2 blocks (c = x + 2 y + 4 z), at least -band.
float Stock::largest_need_4(const Brick& br, int i0, int j0, int k0, float* need2) const {
    float low[8];
    for (int c = 0; c < 8; ++c) {
        const float* v = br.value + local(i0 + 2 * (c & 1), j0 + 2 * ((c >> 1) & 1), k0 + 2 * (c >> 2));
        low[c] = std::min(std::min(std::min(v[0], v[1]), std::min(v[kBrick], v[kBrick + 1])),
                          std::min(std::min(v[kBrick * kBrick], v[kBrick * kBrick + 1]),
                                   std::min(v[kBrick * kBrick + kBrick], v[kBrick * kBrick + kBrick + 1])));
    }
    float lowest = low[0];
    for (int c = 0; c < 8; ++c) {
        lowest = std::min(lowest, low[c]);
        need2[c] = std::max(-float(band_), -low[c]);
    }
    return -lowest;
}

void Stock::note_air_2(Brick& br, int i0, int j0, int k0) const {
    const float air = float(band_);
    for (int c = 0; c < 8; ++c)
        if (br.value[local(i0 + (c & 1), j0 + ((c >> 1) & 1), k0 + (c >> 2))] < air) return;
    br.air_mask |= std::uint64_t(1) << (i0 / 2 + 4 * (j0 / 2) + 16 * (k0 / 2));
}

// dist(p, tau) is the move's signed distance at p, or any value >= tau when it is at least tau.
// skip.pred: the previous move ended at this one's start (chained), has been
// applied (or cannot reach this brick) and this move does not descend; then
// behind its start (s <= 0 along its direction) the nearest cutter position
// is the start itself, which the previous move already applied, so nothing
// there can change. skip.succ: the same ahead of the end for a move that does
// not climb, when the next move (starting at this end) has been applied.
template <class Dist>
void Stock::update_block(Brick& br, const Vec3& corner0, int i0, int j0, int k0, int size, std::uint32_t mi,
                         const Dist& dist, const Skip& skip) {
    std::uint64_t bits = block_bits(i0, j0, k0, size);
    if ((br.air_mask & bits) == bits) return;  // all as far into the air as we keep
    const double half = 0.5 * (size - 1);
    Vec3 c = corner0 + Vec3{i0 + half, j0 + half, k0 + half} * h_;
    double hd = half * kSqrt3 * h_;
    if (skip.pred && (c.x - skip.a.x) * skip.hx + (c.y - skip.a.y) * skip.hy + hd <= 0) return;
    if (skip.succ && (c.x - skip.b.x) * skip.hx + (c.y - skip.b.y) * skip.hy - hd >= 0) return;
    double d = dist(c, hd + band_);
    if (d >= hd + band_) return;  // no corner of the block comes within the band
    if (d <= -(hd + band_)) {     // the whole block is deep inside the sweep
        fill_air(br, i0, j0, k0, size, mi);
        return;
    }
    if (size > 2) {
        int s = size / 2;
        for (int dz = 0; dz < 2; ++dz)
            for (int dy = 0; dy < 2; ++dy)
                for (int dx = 0; dx < 2; ++dx)
                    update_block(br, corner0, i0 + dx * s, j0 + dy * s, k0 + dz * s, s, mi, dist, skip);
        return;
    }
    // The move can raise a corner's value to at most hd - d (Lipschitz).
    const float most = float(hd - d);
    bool changed = false;
    for (int k = k0; k < k0 + size; ++k)
        for (int j = j0; j < j0 + size; ++j)
            for (int i = i0; i < i0 + size; ++i) {
                int l = local(i, j, k);
                float cur = br.value[l];
                if (cur >= most || cur >= float(band_)) continue;
                double tau = -double(cur);
                Vec3 p = corner0 + Vec3{double(i), double(j), double(k)} * h_;
                if (skip.pred && (p.x - skip.a.x) * skip.hx + (p.y - skip.a.y) * skip.hy <= 0) continue;
                if (skip.succ && (p.x - skip.b.x) * skip.hx + (p.y - skip.b.y) * skip.hy >= 0) continue;
                double dv = dist(p, tau);
                if (dv < tau) {
                    br.value[l] = float(std::min(-dv, band_));
                    br.prim[l] = std::int32_t(mi);
                    changed = true;
                }
            }
    if (changed) note_air_2(br, i0, j0, k0);
}

// The ball cutter's version of update_block: the eight children (or corners)
// of a block are evaluated together by BallSweep::eval8. d is the distance
// at the block's centre, slope the L1 norm of its gradient there: the ball's
// sweep distance is convex, so no corner of the block (half-edge e) is
// nearer than d - e * slope, and a block whose corners all need the move to
// come nearer than that (band, or at the corners the negated values they
// hold) cannot change.
//
// chain: the move before this one ended where this one starts (same cutter)
// and has been applied. Then wherever this sweep's nearest point is the
// cutter at the start (behind the start, and not below it on a descending
// move), this move's distance is no smaller than the previous move's, so
// the block cannot change and is skipped.
void Stock::ball_block(Brick& br, const Vec3& corner0, int i0, int j0, int k0, int size, std::uint32_t mi,
                       const BallSweep& ball, double d, double slope, const Skip& skip) {
    const double half = 0.5 * (size - 1);
    const double hd = half * kSqrt3 * h_;
    const double near = d - half * h_ * slope - kCullSlack;  // no corner of the block is nearer
    if (d >= hd + band_ || near >= band_) return;
    if ((skip.pred || skip.succ) && !ball.vertical) {
        Vec3 c = corner0 + Vec3{i0 + half, j0 + half, k0 + half} * h_ - ball.base;
        double sc = c.x * ball.hx + c.y * ball.hy;
        if (skip.pred && sc + hd <= 0 && (ball.v.z >= 0 || c.z - hd >= 0)) return;
        if (skip.succ && sc - hd >= ball.L && (ball.v.z <= 0 || c.z - hd >= ball.v.z)) return;
    }
    if (d <= -(hd + band_)) {
        fill_air(br, i0, j0, k0, size, mi);
        return;
    }
    float need2[8];
    if (size == 4 && near >= double(largest_need_4(br, i0, j0, k0, need2))) return;
    double x[8], y[8], z[8], out[8], slopes[8];
    if (size == 2) {
        int l[8];
        float need = -float(band_);  // the largest negated value: nothing nearer changes no corner
        for (int c = 0; c < 8; ++c) {
            l[c] = local(i0 + (c & 1), j0 + ((c >> 1) & 1), k0 + (c >> 2));
            need = std::max(need, -br.value[l[c]]);
        }
        if (near >= double(need)) return;
        for (int c = 0; c < 8; ++c) {
            x[c] = corner0.x + h_ * (i0 + (c & 1));
            y[c] = corner0.y + h_ * (j0 + ((c >> 1) & 1));
            z[c] = corner0.z + h_ * (k0 + (c >> 2));
        }
        ball.eval8(x, y, z, out);
        bool changed = false;
        for (int c = 0; c < 8; ++c) {
            float cur = br.value[l[c]];
            if (out[c] < -double(cur)) {
                br.value[l[c]] = float(std::min(-out[c], band_));
                br.prim[l[c]] = std::int32_t(mi);
                changed = true;
            }
        }
        if (changed) note_air_2(br, i0, j0, k0);
        return;
    }
    const int s = size / 2;
    const double ch = 0.5 * (s - 1);
    for (int c = 0; c < 8; ++c) {
        x[c] = corner0.x + h_ * (i0 + s * (c & 1) + ch);
        y[c] = corner0.y + h_ * (j0 + s * ((c >> 1) & 1) + ch);
        z[c] = corner0.z + h_ * (k0 + s * (c >> 2) + ch);
    }
    ball.eval8_slope(x, y, z, out, slopes);
    const double child_hd = ch * kSqrt3 * h_ + band_, child_e = ch * h_;
    for (int c = 0; c < 8; ++c) {
        // the entry test of the call below, without the call
        if (out[c] >= child_hd || out[c] - child_e * slopes[c] - kCullSlack >= band_) continue;
        int a = i0 + s * (c & 1), b = j0 + s * ((c >> 1) & 1), e = k0 + s * (c >> 2);
        std::uint64_t bits = block_bits(a, b, e, s);
        if ((br.air_mask & bits) == bits) continue;
        // and the call's test against its corners' values (which returns before any other effect)
        if (s == 2 && out[c] - child_e * slopes[c] - kCullSlack >= double(need2[c])) continue;
        ball_block(br, corner0, a, b, e, s, mi, ball, out[c], slopes[c], skip);
    }
}

// Per worker: the lists cut_brick orders a brick's moves with.
struct Stock::CutScratch {
    std::vector<std::uint32_t> order;  // list positions in processing order
    std::vector<std::uint32_t> pos;
    std::vector<std::pair<double, std::uint32_t>> keyed;
    std::vector<double> centre_slope;
};

void Stock::cut_brick(std::size_t b, const std::uint32_t* moves, std::size_t count, std::size_t chunk_begin,
                      std::size_t chunk_end, const BallSweep* sweeps, CutScratch& scratch) {
    int bi = int(b % std::size_t(nb_[0]));
    int bj = int((b / std::size_t(nb_[0])) % std::size_t(nb_[1]));
    int bk = int(b / (std::size_t(nb_[0]) * std::size_t(nb_[1])));
    const Vec3 corner0 = corner_position(bi * kBrick, bj * kBrick, bk * kBrick);
    const Vec3 c = corner0 + Vec3{3.5, 3.5, 3.5} * h_;
    const double hd = 3.5 * kSqrt3 * h_;
    // Order. A ball's moves go nearest first: by their distance at the brick's
    // centre (then by move), so the corners soon hold about their final values
    // and the later, farther moves are mostly culled against them (ball_block).
    // Other cutters: the moves as given, except that a run of chained
    // descending moves is applied backwards, so each of them finds its
    // successor already applied.
    auto chained = [&](std::size_t k) {  // move k ends where move k + 1 starts
        return k + 1 < moves_.size() && moves_[k].cutter == moves_[k + 1].cutter && moves_[k].b == moves_[k + 1].a;
    };
    auto descending = [&](std::size_t k) { return moves_[k].b.z < moves_[k].a.z; };
    std::vector<std::uint32_t>& order = scratch.order;
    std::vector<std::uint32_t>& pos = scratch.pos;
    std::vector<std::pair<double, std::uint32_t>>& keyed = scratch.keyed;
    std::vector<double>& centre_slope = scratch.centre_slope;
    order.clear();
    pos.resize(count);
    static const BallSweep sweeps_none;
    const bool all_ball = sweeps != nullptr;  // the moves of one cut call share its cutter
    if (all_ball) {
        // A move whose distance at the centre (less the half-diagonal, or its
        // tangent plane's fall over the brick) leaves the whole brick beyond the
        // band changes nothing here (so it counts as applied for the chain's
        // skips below): it is dropped, the others are sorted.
        // A move whose sweep holds the whole brick deep inside (the shaft over
        // the cut surface: most of the bricks a move reaches) gives every corner
        // +band whatever the other moves do, and a corner's value is the largest
        // over the moves: the brick ends all air, as the sorted pass would leave
        // it (it applies that move first, then stops and collapses the brick).
        keyed.clear();
        centre_slope.resize(count);
        for (std::size_t q = 0; q < count; ++q) {
            const BallSweep& sweep = sweeps[moves[q] - chunk_begin];
            double d = ball_value_slope(sweep, c, centre_slope[q]);
            if (d <= -(hd + band_)) {
                air_[b] = 1;
                bricks_[b].reset();
                return;
            }
            pos[q] = 0;
            if (d < hd + band_ && d - 3.5 * h_ * centre_slope[q] - kCullSlack < band_)
                keyed.emplace_back(d, std::uint32_t(q));
        }
        std::sort(keyed.begin(), keyed.end());
        for (const auto& kq : keyed) {
            pos[kq.second] = std::uint32_t(order.size()) + 1;
            order.push_back(kq.second);
        }
    } else {
        for (std::size_t q = 0; q < count;) {
            std::size_t r = q;
            if (descending(moves[q]))
                while (r + 1 < count && moves[r + 1] == moves[r] + 1 && chained(moves[r]) && descending(moves[r + 1])) ++r;
            for (std::size_t k = r + 1; k-- > q;) {
                pos[k] = std::uint32_t(order.size());
                order.push_back(std::uint32_t(k));
            }
            q = r + 1;
        }
    }
    for (std::size_t o = 0; o < order.size(); ++o) {
        const std::uint32_t q = order[o];
        std::uint32_t mi = moves[q];
        const Move& m = moves_[mi];
        const SweepCutter& cutter = cutters_[m.cutter];
        const BallSweep& ball = all_ball ? sweeps[mi - chunk_begin] : sweeps_none;
        const double d_ball = all_ball ? keyed[o].first : 0.0;  // the ball's distance at the centre
        auto dist_general = [&](Vec3 p, double tau) { return cutter.sweep_distance(m.a, m.b, p, tau, nullptr); };
        Brick* br = bricks_[b].get();
        const double slope = all_ball ? centre_slope[q] : kSqrt3;  // see ball_block
        if (!br) {
            if (air_[b]) return;
            double d = all_ball ? d_ball : dist_general(c, hd + band_);
            if (d >= hd + band_) continue;
            if (all_ball && d - 3.5 * h_ * slope - kCullSlack >= band_) continue;
            if (d <= -(hd + band_)) {
                air_[b] = 1;
                return;
            }
            std::unique_ptr<Brick> fresh(new Brick);  // filled below
            std::fill(std::begin(fresh->value), std::end(fresh->value), float(-band_));
            std::fill(std::begin(fresh->prim), std::end(fresh->prim), -2);
            bricks_[b] = std::move(fresh);
            br = bricks_[b].get();
        }
        if (br->air_mask == ~std::uint64_t(0)) break;  // all air: collapses below
        // A neighbour in the chain counts as applied when it has been processed here, or
        // when it is not in this brick's list at all (it cannot reach the brick) and
        // belongs to this chunk or an earlier one.
        Skip skip;
        if (mi > 0 && chained(mi - 1)) {
            bool listed = q > 0 && moves[q - 1] == mi - 1;
            skip.pred = listed ? pos[q - 1] < pos[q] : true;
        }
        if (chained(mi)) {
            bool listed = q + 1 < count && moves[q + 1] == mi + 1;
            skip.succ = listed ? pos[q + 1] < pos[q] : std::size_t(mi) + 1 < chunk_end;
        }
        const bool vertical = m.b.x == m.a.x && m.b.y == m.a.y;
        // Straight up after an applied move, or straight down before one, sweeps
        // nothing that cutter position does not (the shaft is endless).
        if (vertical && ((skip.pred && m.b.z >= m.a.z) || (skip.succ && m.b.z <= m.a.z))) continue;
        skip.pred = skip.pred && (cutter.is_ball() || m.b.z >= m.a.z);
        skip.succ = skip.succ && (cutter.is_ball() || m.b.z <= m.a.z);
        if (all_ball) {
            ball_block(*br, corner0, 0, 0, 0, kBrick, mi, ball, d_ball, slope, skip);
        } else {
            double len = std::hypot(m.b.x - m.a.x, m.b.y - m.a.y);
            if (len > 1e-12) {
                skip.a = m.a;
                skip.b = m.b;
                skip.hx = (m.b.x - m.a.x) / len;
                skip.hy = (m.b.y - m.a.y) / len;
            } else {
                skip.pred = skip.succ = false;
            }
            update_block(*br, corner0, 0, 0, 0, kBrick, mi, dist_general, skip);
        }
    }
    collapse_if_uniform(b);
}

void Stock::cut(const CutterShape& shape, const double* points, std::size_t n, int threads, Progress* progress) {
    if (n == 0) throw InputError("cut path needs at least one point");
    for (std::size_t i = 0; i < 3 * n; ++i)
        if (!std::isfinite(points[i]))
            throw InputError("cut path point " + std::to_string(i / 3) + " has a non-finite " +
                             axis_name(int(i % 3)) + " coordinate");
    if (!(shape.radius > 0)) throw InputError("cutter radius must be positive");
    // Reuse the cutter slot if the same shape was seen before.
    std::uint32_t ci = std::uint32_t(cutters_.size());
    for (std::size_t i = 0; i < cutters_.size(); ++i) {
        const CutterShape& s = cutters_[i].shape();
        if (s.kind == shape.kind && s.radius == shape.radius && s.corner_radius == shape.corner_radius &&
            s.half_angle == shape.half_angle) {
            ci = std::uint32_t(i);
            break;
        }
    }
    if (ci == cutters_.size()) cutters_.emplace_back(shape);
    const std::size_t first = moves_.size();
    const std::size_t count = n == 1 ? 1 : n - 1;
    if (first + count > std::size_t(INT32_MAX) / 2) throw InputError("too many moves for one stock");
    moves_.reserve(first + count);
    for (std::size_t i = 0; i < count; ++i) {
        std::size_t j = n == 1 ? 0 : i + 1;
        moves_.push_back({{points[3 * i], points[3 * i + 1], points[3 * i + 2]},
                          {points[3 * j], points[3 * j + 1], points[3 * j + 2]},
                          ci});
    }
    if (progress) progress->set_total(count);

    const double R = cutters_[ci].radius();
    const bool ball = cutters_[ci].is_ball();
    std::vector<BallSweep> sweeps;
    const std::size_t nbricks = bricks_.size();
    // Per chunk of moves: the (brick, move) pairs in move order, then the touched
    // bricks (ascending) with their moves (a counting sort by brick, in move order).
    std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
    std::vector<std::uint32_t> touched, start, list;
    std::vector<std::uint32_t> slot(nbricks, UINT32_MAX);  // a touched brick's place in `touched`
    constexpr std::size_t kMoveChunk = 8192;
    constexpr std::size_t kMaxPairs = std::size_t(1) << 24;
    std::vector<std::uint32_t> stamp(nbricks, UINT32_MAX);
    // The bricks a move's sweep (plus the band) can reach: the move is cut into
    // pieces no longer than a brick and each piece's box of bricks is visited,
    // every brick once (stamped), skipping bricks that are all air.
    auto for_bricks = [&](std::size_t mi, std::uint32_t tag, auto&& visit) {
        const Move& m = moves_[mi];
        double len = std::hypot(m.b.x - m.a.x, m.b.y - m.a.y);
        int pieces = std::max(1, int(std::ceil(len / (kBrick * h_))));
        for (int piece = 0; piece < pieces; ++piece) {
            Vec3 pa = m.a + (m.b - m.a) * (double(piece) / pieces);
            Vec3 pb = piece + 1 == pieces ? m.b : m.a + (m.b - m.a) * (double(piece + 1) / pieces);
            double mn[3] = {std::min(pa.x, pb.x) - R - band_, std::min(pa.y, pb.y) - R - band_,
                            std::min(pa.z, pb.z) - band_};
            double mx[3] = {std::max(pa.x, pb.x) + R + band_, std::max(pa.y, pb.y) + R + band_, INFINITY};
            int lo[3], hi[3];
            bool empty = false;
            for (int a = 0; a < 3; ++a) {
                double o = comp(origin_, a);
                double l = std::floor((mn[a] - o) / h_ / kBrick);
                double u = std::floor((mx[a] - o) / h_ / kBrick);
                if (l > nb_[a] - 1 || u < 0) empty = true;
                lo[a] = int(std::clamp(l, 0.0, double(nb_[a] - 1)));
                hi[a] = int(std::clamp(u, 0.0, double(nb_[a] - 1)));
            }
            if (empty) continue;
            for (int bk = lo[2]; bk <= hi[2]; ++bk)
                for (int bj = lo[1]; bj <= hi[1]; ++bj)
                    for (int bi = lo[0]; bi <= hi[0]; ++bi) {
                        std::size_t b = brick_index(bi, bj, bk);
                        if (stamp[b] == tag) continue;
                        stamp[b] = tag;
                        if (!bricks_[b] && air_[b]) continue;
                        visit(b);
                    }
        }
    };
    std::size_t c0 = first;
    while (c0 < first + count) {
        if (progress) progress->throw_if_cancelled();
        // Bucket the moves by brick (the chunk ends when the pairs grow many).
        pairs.clear();
        std::size_t c1 = c0;
        while (c1 < first + count && c1 - c0 < kMoveChunk && pairs.size() < kMaxPairs) {
            for_bricks(c1, std::uint32_t(c1), [&](std::size_t b) { pairs.emplace_back(std::uint32_t(b), std::uint32_t(c1)); });
            ++c1;
        }
        touched.clear();
        for (const auto& pr : pairs)
            if (slot[pr.first] == UINT32_MAX) {
                slot[pr.first] = 0;
                touched.push_back(pr.first);
            }
        std::sort(touched.begin(), touched.end());
        start.assign(touched.size() + 1, 0);
        for (std::size_t t = 0; t < touched.size(); ++t) slot[touched[t]] = std::uint32_t(t);
        for (const auto& pr : pairs) ++start[slot[pr.first] + 1];
        for (std::size_t t = 0; t < touched.size(); ++t) start[t + 1] += start[t];
        list.resize(pairs.size());
        {
            std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
            for (const auto& pr : pairs) list[fill[slot[pr.first]]++] = pr.second;
        }
        for (std::uint32_t b : touched) slot[b] = UINT32_MAX;
        // A ball's sweeps are set up once for all the bricks they reach.
        if (ball) {
            sweeps.resize(c1 - c0);
            for (std::size_t mi = c0; mi < c1; ++mi) sweeps[mi - c0] = BallSweep(moves_[mi].a, moves_[mi].b, R);
        }
        parallel_for(touched.size(), 8, threads, nullptr, [&](std::size_t begin, std::size_t end) {
            CutScratch scratch;
            for (std::size_t t = begin; t < end; ++t) {
                if (progress) progress->throw_if_cancelled();
                cut_brick(touched[t], list.data() + start[t], start[t + 1] - start[t], c0, c1,
                          ball ? sweeps.data() : nullptr, scratch);
            }
        });
        if (progress) progress->advance(c1 - c0);
        c0 = c1;
    }
    if (progress) progress->throw_if_cancelled();
}

}  // namespace intaglio
