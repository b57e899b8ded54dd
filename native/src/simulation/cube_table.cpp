#include "simulation/cube_table.hpp"

#include <vector>

namespace intaglio::cube {

namespace {

// The four corners of each face (f = 2 * axis + side), counter-clockwise seen from outside the cube.
constexpr int kFaces[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                              {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};

int edge_between(int c0, int c1) {
    int d = c0 ^ c1;
    int axis = d == 1 ? 0 : (d == 2 ? 1 : 2);
    int xyz[3] = {c0 & 1, (c0 >> 1) & 1, (c0 >> 2) & 1};
    return 4 * axis + xyz[(axis + 1) % 3] + 2 * xyz[(axis + 2) % 3];
}

bool edges_share_face(int e1, int e2) {
    for (const auto& f : kFaces) {
        bool h1 = false, h2 = false;
        for (int k = 0; k < 4; ++k) {
            int e = edge_between(f[k], f[(k + 1) % 4]);
            h1 |= e == e1;
            h2 |= e == e2;
        }
        if (h1 && h2) return true;
    }
    return false;
}

int faces_of(int mask) {
    int out = 0;
    for (int f = 0; f < 6; ++f) {
        int changes = 0;
        for (int k = 0; k < 4; ++k) changes += ((mask >> kFaces[f][k]) & 1) != ((mask >> kFaces[f][(k + 1) % 4]) & 1);
        if (changes == 4) out |= 1 << f;
    }
    return out;
}

Pattern build(int mask, int joined) {
    Pattern p;
    int next[12];
    for (int e = 0; e < 12; ++e) { next[e] = -1; p.edge_loop[e] = -1; }
    auto mat = [&](int c) { return (mask >> c) & 1; };
    for (int fi = 0; fi < 6; ++fi) {
        const int* f = kFaces[fi];
        int edge[4], out[4], n = 0;
        for (int k = 0; k < 4; ++k) {
            int a = f[k], b = f[(k + 1) % 4];
            if (mat(a) != mat(b)) {
                edge[n] = edge_between(a, b);
                out[n] = mat(a);  // leaving the material along the face boundary
                ++n;
            }
        }
        // A segment runs from an edge where the face boundary leaves the material to one where it enters.
        if (n == 2) {
            if (out[0]) next[edge[0]] = edge[1];
            else next[edge[1]] = edge[0];
        } else if (n == 4) {
            p.ambiguous = true;
            // Rotate to In0, Out0, In1, Out1 (counter-clockwise: In0 and Out0 around a material corner).
            int s = out[0] ? 1 : 0;
            int in0 = edge[s], out0 = edge[(s + 1) % 4], in1 = edge[(s + 2) % 4], out1 = edge[(s + 3) % 4];
            if ((joined >> fi) & 1) {  // close each air corner on its own: the material joins across
                next[out0] = in1;
                next[out1] = in0;
            } else {  // close each material corner on its own
                next[out0] = in0;
                next[out1] = in1;
            }
        }
    }
    for (int e = 0; e < 12; ++e) {
        if (next[e] < 0 || p.edge_loop[e] >= 0) continue;
        int id = p.loop_count++;
        int seq[12], len = 0;
        int cur = e;
        do {
            p.edge_loop[cur] = std::int8_t(id);
            seq[len++] = cur;
            cur = next[cur];
        } while (cur != e && len < 12);
        // Following next() turns the loop so its normal points into the material; reverse it.
        p.loop_size[id] = std::uint8_t(len);
        for (int k = 0; k < len; ++k) p.loop_edges[id][k] = std::int8_t(seq[len - 1 - k]);
        p.loop_apex[id] = -1;
        for (int apex = 0; apex < len && p.loop_apex[id] < 0; ++apex) {
            bool ok = true;
            for (int k = 2; k + 1 <= len - 1 && ok; ++k) {
                int other = p.loop_edges[id][(apex + k) % len];
                if (edges_share_face(p.loop_edges[id][apex], other)) ok = false;
            }
            if (ok) p.loop_apex[id] = std::int8_t(apex);
        }
    }
    return p;
}

// Patterns 0..255: every face kept apart; then, for each mask with ambiguous faces, one
// per non-empty subset of them joined (subsets numbered by their bits in face order).
struct Table {
    std::uint8_t ambiguous[256];
    std::int32_t offset[256];  // of the mask's joined patterns, less one (subset 1 is at offset + 1)
    std::vector<Pattern> patterns;
    Table() {
        for (int mask = 0; mask < 256; ++mask) patterns.push_back(build(mask, 0));
        for (int mask = 0; mask < 256; ++mask) {
            ambiguous[mask] = std::uint8_t(faces_of(mask));
            int faces[6], n = 0;
            for (int f = 0; f < 6; ++f)
                if ((ambiguous[mask] >> f) & 1) faces[n++] = f;
            offset[mask] = std::int32_t(patterns.size()) - 1;
            for (int sub = 1; sub < (1 << n); ++sub) {
                int joined = 0;
                for (int k = 0; k < n; ++k)
                    if ((sub >> k) & 1) joined |= 1 << faces[k];
                patterns.push_back(build(mask, joined));
            }
        }
    }
};

const Table kTable;

}  // namespace

int ambiguous_faces(int mask) { return kTable.ambiguous[mask & 255]; }

int pattern_index(int mask, int joined) {
    mask &= 255;
    const int amb = kTable.ambiguous[mask];
    joined &= amb;
    if (!joined) return mask;
    int sub = 0, k = 0;
    for (int f = 0; f < 6; ++f)
        if ((amb >> f) & 1) {
            if ((joined >> f) & 1) sub |= 1 << k;
            ++k;
        }
    return kTable.offset[mask] + sub;
}

const Pattern& pattern_at(int index) { return kTable.patterns[std::size_t(index)]; }

}  // namespace intaglio::cube
