// The removed volume, integrated over the stock's columns from the field's
// own primitives (see Stock::removed_volume in stock.hpp).
#include <algorithm>
#include <cmath>
#include <vector>

#include "simulation/stock.hpp"

namespace intaglio {

namespace {

constexpr int kSub = Stock::kVolumeSamples;  // samples per cell edge

// The overlap of the sample interval [c - w/2, c + w/2] with [lo, hi].
double overlap(double c, double w, double lo, double hi) {
    return std::max(0.0, std::min(c + 0.5 * w, hi) - std::max(c - 0.5 * w, lo));
}

}  // namespace

// Where the vertical line at (x, y) enters the move's swept solid coming up
// from zl (outside it, d > 0) towards zu (inside, d < 0): Newton on the signed
// distance, kept in the bracket and bisecting when a step leaves it.
double Stock::sweep_bottom(const Move& m, double x, double y, double zl, double zu, double dl, double du) const {
    const SweepCutter& c = cutters_[m.cutter];
    double z = zl + (zu - zl) * dl / (dl - du);
    for (int it = 0; it < 60; ++it) {
        Vec3 g;
        double d = c.sweep_distance(m.a, m.b, {x, y, z}, INFINITY, &g);
        if (std::fabs(d) <= 1e-12) return z;
        if (d > 0) zl = z; else zu = z;
        if (zu - zl <= 1e-12) break;
        // d(z + dz) ~ d + g.z dz; at the solid's underside g points down (g.z < 0)
        double next = g.z < 0 ? z - d / g.z : 0.5 * (zl + zu);
        if (!(next > zl && next < zu)) next = 0.5 * (zl + zu);
        z = next;
    }
    return 0.5 * (zl + zu);
}

// The top of the material over (x, y) once move m has cut, given the top
// before it. Every swept solid reaches up without end (the shaft), so the
// material over a point is one interval from the stock's bottom to the lowest
// underside of the sweeps there.
double Stock::cut_column(const Move& m, double x, double y, double top) const {
    if (top <= lo_.z) return top;
    const SweepCutter& c = cutters_[m.cutter];
    // A sweep reaches at most the cutter radius from its axis segment in xy.
    double vx = m.b.x - m.a.x, vy = m.b.y - m.a.y, px = x - m.a.x, py = y - m.a.y;
    double uu = vx * vx + vy * vy;
    double t = uu > 0 ? std::clamp((px * vx + py * vy) / uu, 0.0, 1.0) : 0.0;
    double ex = px - t * vx, ey = py - t * vy;
    if (ex * ex + ey * ey > c.radius() * c.radius()) return top;
    double du = c.sweep_distance(m.a, m.b, {x, y, top}, 0.0);
    if (du >= 0) return top;  // its underside is above the material's top
    double dl = c.sweep_distance(m.a, m.b, {x, y, lo_.z}, INFINITY);
    if (dl <= 0) return lo_.z;  // cut through to the stock's bottom
    return sweep_bottom(m, x, y, lo_.z, top, dl, du);
}

void Stock::moves_by_column(std::vector<std::uint32_t>& start, std::vector<std::int32_t>& list, double margin) const {
    const std::size_t columns = std::size_t(nb_[0]) * std::size_t(nb_[1]);
    const double span = kBrick * h_;
    auto range = [&](const Move& m, int& x0, int& x1, int& y0, int& y1) {
        double r = cutters_[m.cutter].radius() + margin;
        x0 = std::max(0, int(std::floor((std::min(m.a.x, m.b.x) - r - origin_.x) / span)));
        x1 = std::min(nb_[0] - 1, int(std::floor((std::max(m.a.x, m.b.x) + r - origin_.x) / span)));
        y0 = std::max(0, int(std::floor((std::min(m.a.y, m.b.y) - r - origin_.y) / span)));
        y1 = std::min(nb_[1] - 1, int(std::floor((std::max(m.a.y, m.b.y) + r - origin_.y) / span)));
    };
    start.assign(columns + 1, 0);
    for (int pass = 0; pass < 2; ++pass) {
        std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
        for (std::size_t q = 0; q < moves_.size(); ++q) {
            int x0, x1, y0, y1;
            range(moves_[q], x0, x1, y0, y1);
            for (int y = y0; y <= y1; ++y)
                for (int x = x0; x <= x1; ++x) {
                    std::size_t bc = std::size_t(y) * std::size_t(nb_[0]) + std::size_t(x);
                    if (pass == 0) ++start[bc + 1];
                    else list[fill[bc]++] = std::int32_t(q);
                }
        }
        if (pass == 0) {
            for (std::size_t bc = 0; bc < columns; ++bc) start[bc + 1] += start[bc];
            list.resize(start.back());
        }
    }
}

// Candidate moves of the corner columns [i0, i1] x [j0, j1]: the moves that
// decide any of their stored corners short of deep material.
void Stock::column_moves(int i0, int i1, int j0, int j1, std::vector<std::int32_t>& out) const {
    out.clear();
    for (int J = j0; J <= std::min(j1, nc_[1] - 1); ++J)
        for (int I = i0; I <= std::min(i1, nc_[0] - 1); ++I) {
            for (int bk = 0; bk < nb_[2]; ++bk) {
                const Brick* br = bricks_[brick_index(I >> 3, J >> 3, bk)].get();
                if (!br) continue;
                for (int k = 0; k < kBrick; ++k) {
                    int l = local(I & 7, J & 7, k);
                    std::int32_t p = br->prim[l];
                    if (p < 0 || !(br->value[l] > -float(band_))) continue;
                    if (std::find(out.begin(), out.end(), p) == out.end()) out.push_back(p);
                }
            }
        }
}

double Stock::lowest_over(const Move& m, double cx, double cy, double radius) const {
    const SweepCutter& c = cutters_[m.cutter];
    double vx = m.b.x - m.a.x, vy = m.b.y - m.a.y, px = cx - m.a.x, py = cy - m.a.y;
    double uu = vx * vx + vy * vy;
    double t = uu > 0 ? std::clamp((px * vx + py * vy) / uu, 0.0, 1.0) : 0.0;
    double ex = px - t * vx, ey = py - t * vy, reach = c.radius() + radius;
    double ee = ex * ex + ey * ey;  // (std::hypot is several times slower; no overflow at these sizes)
    if (ee > reach * reach) return INFINITY;
    double rho = std::sqrt(ee) - radius;
    if (rho > c.radius()) return INFINITY;
    return std::min(m.a.z, m.b.z) + c.shape().profile_height(std::clamp(rho, 0.0, c.radius()));
}

// The material's tops over the samples of one brick column's cells (kBrick^2
// cells, kVolumeSamples^2 each, hi.z before any cut): first each cell's
// corner-deciding moves, which usually set the depth, then every other move
// that can reach the column, skipped (for the column, then per cell) when it
// can reach no lower than the tops there.
void Stock::cut_brick_column(int bi, int bj, const std::int32_t* reach, std::size_t n_reach,
                             std::vector<std::int32_t>& moves, std::vector<double>& tops) const {
    constexpr int S = kSub * kSub;
    const double w = h_ / kSub;
    tops.assign(std::size_t(kBrick * kBrick * S), hi_.z);
    auto sample = [&](int i, int j, int a, int b) -> double& {
        return tops[std::size_t((((j - bj * kBrick) * kBrick + (i - bi * kBrick)) * kSub + b) * kSub + a)];
    };
    auto each_cell = [&](auto&& body) {
        for (int j = bj * kBrick; j < (bj + 1) * kBrick && j + 1 < nc_[1]; ++j)
            for (int i = bi * kBrick; i < (bi + 1) * kBrick && i + 1 < nc_[0]; ++i) body(i, j);
    };
    auto cut_cell = [&](const Move& m, int i, int j) {
        for (int b = 0; b < kSub; ++b)
            for (int a = 0; a < kSub; ++a) {
                double& top = sample(i, j, a, b);
                top = cut_column(m, origin_.x + (i + (a + 0.5) / kSub) * h_, origin_.y + (j + (b + 0.5) / kSub) * h_, top);
            }
    };
    each_cell([&](int i, int j) {
        column_moves(i, i + 1, j, j + 1, moves);
        for (std::int32_t q : moves) cut_cell(moves_[std::size_t(q)], i, j);
    });
    const double highest = *std::max_element(tops.begin(), tops.end());
    const double span = kBrick * h_;
    const double bcx = origin_.x + (bi + 0.5) * span, bcy = origin_.y + (bj + 0.5) * span;
    const double cell_reach = (h_ - w) * 0.7071067811865476;  // cell centre to its farthest sample
    for (std::size_t r = 0; r < n_reach; ++r) {
        const Move& m = moves_[std::size_t(reach[r])];
        if (lowest_over(m, bcx, bcy, (span - w) * 0.7071067811865476) >= highest) continue;
        each_cell([&](int i, int j) {
            double low = lowest_over(m, origin_.x + (i + 0.5) * h_, origin_.y + (j + 0.5) * h_, cell_reach);
            double& first = sample(i, j, 0, 0);
            if (low >= *std::max_element(&first, &first + S)) return;
            cut_cell(m, i, j);  // a corner's own move again finds its underside at the top: no change
        });
    }
}

double Stock::removed_volume(int threads, Progress* progress) const {
    const std::size_t columns = std::size_t(nb_[0]) * std::size_t(nb_[1]);
    std::vector<std::uint32_t> start;
    std::vector<std::int32_t> reach;
    moves_by_column(start, reach);
    std::vector<double> part(columns, 0.0);
    const double w = h_ / kSub;
    if (progress) progress->set_total(columns);
    parallel_for(columns, 4, threads, progress, [&](std::size_t begin, std::size_t end) {
        std::vector<std::int32_t> moves;
        std::vector<double> tops;
        for (std::size_t bc = begin; bc < end; ++bc) {
            if (start[bc + 1] == start[bc]) continue;  // no move reaches over it: uncut
            const int bi = int(bc % std::size_t(nb_[0])), bj = int(bc / std::size_t(nb_[0]));
            cut_brick_column(bi, bj, reach.data() + start[bc], start[bc + 1] - start[bc], moves, tops);
            double sum = 0;
            for (int j = bj * kBrick; j < (bj + 1) * kBrick && j + 1 < nc_[1]; ++j)
                for (int i = bi * kBrick; i < (bi + 1) * kBrick && i + 1 < nc_[0]; ++i)
                    for (int b = 0; b < kSub; ++b)
                        for (int a = 0; a < kSub; ++a) {
                            double wx = overlap(origin_.x + (i + (a + 0.5) / kSub) * h_, w, lo_.x, hi_.x);
                            double wy = overlap(origin_.y + (j + (b + 0.5) / kSub) * h_, w, lo_.y, hi_.y);
                            int l = (((j - bj * kBrick) * kBrick + (i - bi * kBrick)) * kSub + b) * kSub + a;
                            sum += wx * wy * (hi_.z - tops[std::size_t(l)]);
                        }
            part[bc] = sum;
        }
    });
    double total = 0;
    for (double p : part) total += p;  // in a fixed order: the same bits at any thread count
    return total;
}

}  // namespace intaglio
