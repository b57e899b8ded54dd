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

// The top of the material over (x, y): the stock's top, or lower where one of
// the candidate moves' sweeps reaches below it (at least the stock's bottom).
// Every swept solid reaches up without end (the shaft), so the material over
// a point is one interval from the bottom to the lowest sweep's underside.
double Stock::column_top(double x, double y, const std::int32_t* moves, std::size_t n) const {
    double top = hi_.z;
    for (std::size_t q = 0; q < n; ++q) {
        const Move& m = moves_[std::size_t(moves[q])];
        const SweepCutter& c = cutters_[m.cutter];
        // A sweep reaches at most the cutter radius from its axis segment in xy.
        double vx = m.b.x - m.a.x, vy = m.b.y - m.a.y, px = x - m.a.x, py = y - m.a.y;
        double uu = vx * vx + vy * vy;
        double t = uu > 0 ? std::clamp((px * vx + py * vy) / uu, 0.0, 1.0) : 0.0;
        double ex = px - t * vx, ey = py - t * vy;
        if (ex * ex + ey * ey > c.radius() * c.radius()) continue;
        double du = c.sweep_distance(m.a, m.b, {x, y, top}, 0.0);
        if (du >= 0) continue;  // its underside is above the material's top found so far
        double dl = c.sweep_distance(m.a, m.b, {x, y, lo_.z}, INFINITY);
        if (dl <= 0) return lo_.z;  // cut through to the stock's bottom
        top = sweep_bottom(m, x, y, lo_.z, top, dl, du);
    }
    return top;
}

// Candidate moves of the cell column (i, j): the moves that decide any
// stored corner of its four corner columns short of deep material.
void Stock::column_moves(int i, int j, std::vector<std::int32_t>& out) const {
    out.clear();
    for (int dj = 0; dj < 2; ++dj)
        for (int di = 0; di < 2; ++di) {
            int I = i + di, J = j + dj;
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

double Stock::removed_volume(int threads, Progress* progress) const {
    const std::size_t columns = std::size_t(nb_[0]) * std::size_t(nb_[1]);
    std::vector<double> part(columns, 0.0);
    const double w = h_ / kSub;
    if (progress) progress->set_total(columns);
    // the first and last corners inside the footprint, and the layer half way up
    int first[2], last[2];
    for (int a = 0; a < 2; ++a) {
        double o = a == 0 ? origin_.x : origin_.y, l = a == 0 ? lo_.x : lo_.y, u = a == 0 ? hi_.x : hi_.y;
        first[a] = int(std::ceil((l - o) / h_));
        last[a] = std::max(first[a], int(std::floor((u - o) / h_)));
    }
    const int kmid = int(std::floor((0.5 * (lo_.z + hi_.z) - origin_.z) / h_));
    parallel_for(columns, 4, threads, progress, [&](std::size_t begin, std::size_t end) {
        std::vector<std::int32_t> moves;
        for (std::size_t bc = begin; bc < end; ++bc) {
            const int bi = int(bc % std::size_t(nb_[0])), bj = int(bc / std::size_t(nb_[0]));
            double sum = 0;
            for (int j = bj * kBrick; j < (bj + 1) * kBrick && j + 1 < nc_[1]; ++j)
                for (int i = bi * kBrick; i < (bi + 1) * kBrick && i + 1 < nc_[0]; ++i) {
                    double wx[kSub], wy[kSub], xs[kSub], ys[kSub];
                    double area = 0;
                    for (int a = 0; a < kSub; ++a) {
                        xs[a] = origin_.x + (i + (a + 0.5) / kSub) * h_;
                        ys[a] = origin_.y + (j + (a + 0.5) / kSub) * h_;
                        wx[a] = overlap(xs[a], w, lo_.x, hi_.x);
                        wy[a] = overlap(ys[a], w, lo_.y, hi_.y);
                        area += wx[a];
                    }
                    if (area == 0 || wy[0] + wy[kSub - 1] == 0) continue;
                    column_moves(i, j, moves);
                    if (moves.empty()) {
                        // No move decides a corner near the surface: the column is uncut, or
                        // cut through so long ago that its bricks are uniform air. Ask a corner
                        // inside the footprint, half way up.
                        int I = std::clamp(i, first[0], last[0]), J = std::clamp(j, first[1], last[1]);
                        if (value(I, J, kmid) < 0) continue;
                        for (int b = 0; b < kSub; ++b)
                            for (int a = 0; a < kSub; ++a) sum += wx[a] * wy[b] * (hi_.z - lo_.z);
                        continue;
                    }
                    for (int b = 0; b < kSub; ++b)
                        for (int a = 0; a < kSub; ++a) {
                            if (wx[a] * wy[b] == 0) continue;
                            double top = column_top(xs[a], ys[b], moves.data(), moves.size());
                            sum += wx[a] * wy[b] * (hi_.z - top);
                        }
                }
            part[bc] = sum;
        }
    });
    double total = 0;
    for (double p : part) total += p;  // in a fixed order: the same bits at any thread count
    return total;
}

}  // namespace intaglio
