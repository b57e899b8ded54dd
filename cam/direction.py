"""Cut direction: the one definition every strategy uses (bpy-free).

Seen from +Z, a tool turning clockwise (M3, the only spindle direction our
posts write) climb-mills when the uncut material is on its RIGHT as it moves,
and conventional-mills when the material is on its LEFT. So, for climb:

* the outside of a part is cut clockwise (the part is on the right);
* holes, pockets and the walls around the outer boundary of a cleared region
  are cut counter-clockwise (the wall is on the right);
* around an island left standing in a cleared region the tool runs clockwise
  (the island is on the right).

A strategy knows on which side of a path, as it computed it, the material
lies (e.g. the engine's offsets keep the offset region on their left); it
calls `orient()` with that side and gets the path in the direction the user
asked for. Reversing is the only operation: a path's geometry never changes.
"""
from __future__ import annotations

import numpy as np

LEFT, RIGHT = "LEFT", "RIGHT"


def material_side(climb: bool = True, spindle_clockwise: bool = True) -> str:
    """The side of the moving tool the uncut material must be on (LEFT or RIGHT)."""
    return RIGHT if bool(climb) == bool(spindle_clockwise) else LEFT


def runs_reversed(material_on: str, climb: bool = True, spindle_clockwise: bool = True) -> bool:
    """Whether a path with the material on `material_on` (LEFT/RIGHT) must run backwards."""
    if material_on not in (LEFT, RIGHT):
        raise ValueError(f"material side must be LEFT or RIGHT, got {material_on!r}")
    return material_on != material_side(climb, spindle_clockwise)


def orient(path: np.ndarray, material_on: str, climb: bool = True, spindle_clockwise: bool = True) -> np.ndarray:
    """`path` (K, d) in the direction that puts the material on the wanted side.

    material_on: the side (LEFT/RIGHT) the material lies on for `path` as given.
    Returns the path itself or a reversed copy.
    """
    if not runs_reversed(material_on, climb, spindle_clockwise):
        return path
    return np.ascontiguousarray(path[::-1])
