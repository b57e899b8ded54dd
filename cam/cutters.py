"""From the tool library's Tool to the engine's cutter shapes.

engine_cutter(tool) -> intaglio_native.Cutter
    The engine cutter of the same shape and size (mm).

offset_cutter(tool, leave) -> (intaglio_native.Cutter, tip_lift)
    A cutter for leaving `leave` mm of stock on the model: dropping it gives a
    tip height from which the real tool's tip is `tip_lift` mm higher. See the
    function for the method and where it is exact.
"""
from __future__ import annotations

import math

import intaglio_native as ig

from .tools import Tool


def engine_cutter(tool: Tool) -> ig.Cutter:
    """The intaglio_native cutter for `tool` (FLAT, BALL, BULL, V or TAPERED; length = flute length).

    Raises ValueError naming the bad parameter (Tool.validate and the engine's own checks).
    """
    tool.validate()
    if tool.kind == "FLAT":
        return ig.FlatCutter(tool.diameter, tool.flute_length)
    if tool.kind == "BALL":
        return ig.BallCutter(tool.diameter, tool.flute_length)
    if tool.kind == "BULL":
        return ig.BullCutter(tool.diameter, tool.corner_radius, tool.flute_length)
    if tool.kind == "TAPERED":
        return ig.TaperedBallCutter(tool.diameter, tool.tip_radius, tool.taper_angle, tool.flute_length)
    return ig.VCutter(tool.diameter, tool.angle, tool.flute_length)


def offset_cutter(tool: Tool, leave: float) -> tuple[ig.Cutter, float]:
    """A cutter for leaving `leave` mm of stock, and the lift from its tip to the tool's tip.

    Leaving stock means keeping the tool `leave` mm away from the model
    everywhere, i.e. dropping the tool onto the model grown by `leave`. That
    is the same as dropping the tool grown by a ball of radius `leave`
    (Minkowski sum) onto the model itself; the grown tool's lowest point is
    below the tool's tip, so the tool's tip is that much *above* the grown
    tool's drop height (not below it):

    - FLAT d:        grown = BULL (d + 2 leave, corner leave),      lift = leave (exact)
    - BALL d:        grown = BALL (d + 2 leave),                    lift = leave (exact)
    - BULL d, r:     grown = BULL (d + 2 leave, corner r + leave),  lift = leave (exact)
    - V d, angle a:  the exact grown shape is a cone with a ball tip, which the
      engine has no profile for; we use the sharp cone of the same angle whose
      flank is the grown flank: V (d + 2 leave), its apex leave / sin(a/2)
      below the tool's tip, lift = leave / sin(a/2). That cone contains the
      exact grown shape (the tip ball is inscribed in it, and its full radius
      is reached lower), so it never leaves less than `leave`; it leaves
      exactly `leave` wherever the contact is on the flank, and more in
      grooves narrower than the cone where the ball tip would have touched.
    - TAPERED d, tip r, taper a: grown = TAPERED (d + 2 leave, tip r + leave,
      taper a), lift = leave. The tip ball and the flank grow exactly (the
      cone under the flank keeps its apex at the tip ball's centre); only the
      sharp edge where the flank meets the shank would be rounded by the
      exact sum: the grown cutter keeps it sharp, a sliver at most
      leave (1/cos(a/2) - 1) thick (2 um for leave 0.5 mm, a = 10 deg)
      outside the exact shape. So it never leaves less than `leave`; it
      leaves more only where the rim touches (walls steeper than the flank),
      where its tip stands at most leave tan(a/2) higher than needed.

    leave == 0 returns (engine_cutter(tool), 0.0). Raises ValueError for a
    negative or non-finite leave.
    """
    if not math.isfinite(leave) or leave < 0:
        raise ValueError(f"stock to leave must be a non-negative number of mm, got {leave!r}")
    base = engine_cutter(tool)
    if leave == 0:
        return base, 0.0
    d = tool.diameter + 2 * leave
    length = tool.flute_length + leave
    if tool.kind == "FLAT":
        return ig.BullCutter(d, leave, length), leave
    if tool.kind == "BALL":
        return ig.BallCutter(d, length), leave
    if tool.kind == "BULL":
        return ig.BullCutter(d, tool.corner_radius + leave, length), leave
    if tool.kind == "TAPERED":
        return ig.TaperedBallCutter(d, tool.tip_radius + leave, tool.taper_angle, length), leave
    half = math.radians(tool.angle / 2.0)
    return ig.VCutter(d, tool.angle, length), leave / math.sin(half)
