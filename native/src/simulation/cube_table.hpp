// The surface pieces inside one grid cube for each of the 256 sign patterns,
// built at start-up from first principles rather than typed in: on each face
// the crossings are joined by segments (on a face with two diagonal
// material corners the material corners are kept apart), and the segments of
// the six faces chain into closed loops. Each loop is one connected surface
// component of the cube (one marching-cubes polygon, one dual-contouring
// vertex). Because two cubes sharing a face make the same choice on it, the
// pieces fit together into a closed manifold.
//
// Corners: c = x + 2y + 4z. Edges: id = 4 * axis + a + 2 b, where a and b are
// the corner's coordinates along the axes (axis + 1) % 3 and (axis + 2) % 3.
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

const Pattern& pattern(int mask);  // mask bit c set = corner c is material

inline int edge_corner(int edge, int end) {  // end 0: low corner, 1: high corner
    int axis = edge >> 2, a = edge & 1, b = (edge >> 1) & 1;
    int xyz[3];
    xyz[axis] = end;
    xyz[(axis + 1) % 3] = a;
    xyz[(axis + 2) % 3] = b;
    return xyz[0] + 2 * xyz[1] + 4 * xyz[2];
}

}  // namespace intaglio::cube
