// The surface pieces inside one grid cube for each of the 256 sign patterns and
// each way of resolving its ambiguous faces, built at start-up from first
// principles rather than typed in: on each face the crossings are joined by
// segments, and the segments of the six faces chain into closed loops. Each loop
// is one connected surface component of the cube (one marching-cubes polygon, one
// dual-contouring vertex). A face with two diagonal material corners (and two air
// ones) is ambiguous: its material corners are kept apart (the air joins across
// the face), or, where the caller says so (`joined`), joined (the air corners are
// kept apart). As long as two cubes sharing a face make the same choice on it
// (the contouring decides each face once, from the field at its centre), the
// pieces fit together into a closed manifold.
//
// Corners: c = x + 2y + 4z. Edges: id = 4 * axis + a + 2 b, where a and b are
// the corner's coordinates along the axes (axis + 1) % 3 and (axis + 2) % 3.
// Faces: f = 2 * axis + side (the face at coordinate `side` along `axis`).
#pragma once
#include <cstdint>

namespace intaglio::cube {

struct Pattern {
    std::uint8_t loop_count = 0;
    bool ambiguous = false;              // some face has two diagonal material corners
    std::int8_t edge_loop[12];           // loop of a crossing edge, -1 if no crossing
    std::uint8_t loop_size[4] = {0, 0, 0, 0};
    std::int8_t loop_edges[4][12];       // edges in order, counter-clockwise seen from the air
    std::int8_t loop_apex[4] = {-1, -1, -1, -1};  // fan apex (position in the loop) whose
                                          // diagonals all cross the cube's interior; -1: none
};

// Bit f set: face f of the sign pattern `mask` (bit c set = corner c is material) is ambiguous.
int ambiguous_faces(int mask);

// The pattern of `mask` with the ambiguous faces in `joined` (bit f: face f; the other
// bits are ignored) joining their material corners: an index below 65536, equal to
// mask when no ambiguous face joins.
int pattern_index(int mask, int joined);
const Pattern& pattern_at(int index);
inline const Pattern& pattern(int mask) { return pattern_at(mask & 255); }  // every face kept apart

inline int edge_corner(int edge, int end) {  // end 0: low corner, 1: high corner
    int axis = edge >> 2, a = edge & 1, b = (edge >> 1) & 1;
    int xyz[3];
    xyz[axis] = end;
    xyz[(axis + 1) % 3] = a;
    xyz[(axis + 2) % 3] = b;
    return xyz[0] + 2 * xyz[1] + 4 * xyz[2];
}

}  // namespace intaglio::cube
