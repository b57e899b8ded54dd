"""The toolpath type every operation returns and every post consumes.

A Toolpath is an ordered list of passes. A pass is a continuous cut at feed
rate through (N, 3) float64 points in mm (world/program coordinates). Between
passes the tool retracts to safe_z, rapids to above the next pass's start and
plunges at the plunge feed, unless the next pass is `linked`: then it moves at
feed straight from the previous end to its start (the link is known to stay
inside material already cleared).

An operation makes one toolpath per tool, in cutting order (cam.operations.compute
returns them as a list): most make one; a V-carve with a floor tool makes the
floor clearing (part FLOOR) and then the V-bit's carving.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .tools import Tool


FLOOR = "floor"
PARTS = (FLOOR,)  # the parts an operation's toolpaths may be besides its own ("")


def part_name(operation_name: str, part: str = "") -> str:
    """The name of an operation's toolpath `part` (Toolpath.part): the operation's own name for its
    own toolpath, "<name> (floor)" for a V-carve's floor clearing."""
    return f"{operation_name} ({part})" if part else operation_name


def floor_name(operation_name: str) -> str:
    """The name of a V-carve's floor clearing toolpath."""
    return part_name(operation_name, FLOOR)


@dataclass
class Pass:
    points: np.ndarray  # (N, 3) float64, mm
    linked: bool = False  # stay down from the previous pass's end
    # The lowest tip height at the pass start above which the cutter touches no material, as
    # the strategy's own stock model knows it (mm; None: unknown). The post ramps down from just
    # above it instead of from the job's ramp height, and goes straight down where it is no
    # higher than the start (the start is in the air).
    entry_top: float | None = None

    def __post_init__(self) -> None:
        pts = np.ascontiguousarray(self.points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ValueError(f"a pass needs (N, 3) points, got shape {pts.shape}")
        if len(pts) == 0:
            raise ValueError("a pass needs at least one point")
        if not np.isfinite(pts).all():
            bad = int(np.flatnonzero(~np.isfinite(pts).all(axis=1))[0])
            raise ValueError(f"pass point {bad} is not finite")
        self.points = pts


@dataclass
class Toolpath:
    name: str
    tool: Tool
    passes: list[Pass] = field(default_factory=list)
    safe_z: float = 5.0  # mm: height for rapids between passes
    kind: str = ""  # the operation kind that made it
    empty_reason: str = ""  # why it has no passes, in the user's terms (set by the strategy)
    # Which of its operation's toolpaths this is: "" the operation's own, FLOOR a V-carve's floor
    # clearing with its second (flat) tool, cut before it. It names the toolpath: part_name().
    part: str = ""

    @property
    def point_count(self) -> int:
        return sum(len(p.points) for p in self.passes)

    def is_empty(self) -> bool:
        return not self.passes

    def bounds(self) -> np.ndarray:
        """[[xmin, ymin, zmin], [xmax, ymax, zmax]] of all cut points."""
        if not self.passes:
            raise ValueError(f"toolpath '{self.name}' is empty")
        pts = np.concatenate([p.points for p in self.passes])
        return np.stack([pts.min(axis=0), pts.max(axis=0)])

    def cutting_length(self) -> float:
        """Length of the feed moves inside passes, in mm."""
        return float(sum(np.linalg.norm(np.diff(p.points, axis=0), axis=1).sum() for p in self.passes))
