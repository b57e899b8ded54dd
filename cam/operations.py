"""The operation kinds Intaglio offers, whether each is available in this
build, and the bpy-free entry point that computes one.

An operation kind is available when the engine loads with the functions it
needs and the strategies (cam.strategies) import. This module imports neither
until it is asked (the add-on lists the kinds even when the engine cannot
load); `unavailable_reason()` says plainly what is missing and `compute()`
refuses such a kind: no placeholder toolpaths.

compute(kind_id, inputs, tool, params, progress, cancel, name) -> list[Toolpath]
    The operation's toolpaths in cutting order, one per tool (cam.strategies):
    named after the operation (cam.toolpath.part_name), kind set; a part that came
    out empty (a floor with nothing to clear) is left out, the own one never.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .toolpath import Toolpath, part_name
from .tools import Tool


@dataclass(frozen=True)
class OperationKind:
    id: str
    label: str
    description: str
    source: str  # "MESH": selected meshes; "CURVE": closed curve and text outlines; "PATH": open or closed
    engine_symbols: tuple[str, ...]  # intaglio_native names it needs (its strategy: cam.strategies)


KINDS: dict[str, OperationKind] = {
    k.id: k
    for k in (
        OperationKind("RASTER", "Raster finish", "Parallel drop-cutter passes over the model", "MESH",
                      ("drop_cutter",)),
        OperationKind("WATERLINE", "Waterline", "Constant-Z loops around the model", "MESH",
                      ("waterline",)),
        OperationKind("STEEP_SHALLOW", "Steep and shallow", "Waterline on steep walls, raster on shallow floors",
                      "MESH", ("waterline", "drop_cutter")),
        OperationKind("PROFILE", "Profile", "Cut along curve or text outlines (inside, outside or on the line)",
                      "CURVE", ("VoronoiDiagram", "offset")),
        OperationKind("POCKET", "Pocket", "Clear the inside of closed outlines with offset loops", "CURVE",
                      ("VoronoiDiagram", "offset")),
        OperationKind("VCARVE", "V-carve", "Medial-axis V-bit carving of outlines and lettering", "CURVE",
                      ("VoronoiDiagram", "vcarve")),
        # New kinds are appended: the enum numbers of the kinds saved in .blend files stay.
        OperationKind("ROUGHING", "3D roughing",
                      "Clear the stock down to the model plus stock to leave in Z levels (flat or bull end mill)",
                      "MESH", ("waterline", "drop_cutter", "OutlineRegion")),
        OperationKind("REST", "Rest finish", "A smaller tool finishes only where the operations above left "
                      "more than a threshold", "MESH", ("drop_cutter", "HeightMap")),
        OperationKind("PENCIL", "Pencil", "One pass along each concave crease, where the tool touches the "
                      "model on two sides", "MESH", ("drop_cutter", "HeightMap")),
        OperationKind("ENGRAVE", "Engrave", "The tool follows open and closed curves and single-line text at a "
                      "depth below them, or below a relief they are projected onto", "PATH", ("drop_cutter",)),
        OperationKind("INLAY_POCKET", "V-carve inlay pocket", "The female part of a V-carve inlay: the outlines "
                      "V-carved to the pocket depth (pair it with an inlay plug of the same settings)", "CURVE",
                      ("VoronoiDiagram", "vcarve")),
        OperationKind("INLAY_PLUG", "V-carve inlay plug", "The male part of a V-carve inlay, cut in its own board: "
                      "the outlines' surroundings V-carved, mirrored left to right, to fit the pocket at the glue "
                      "gap", "CURVE", ("VoronoiDiagram", "vcarve")),
    )
}


# The V-carve kinds: a V-bit with an optional flat floor tool (params["floor_tool"]; its toolpath,
# part cam.toolpath.FLOOR, comes first).
# (Not the inlay pocket: a floor tool's round cannot reach its floor's corners, where the plug must fit.)
FLOOR_TOOL_KINDS = frozenset({"VCARVE", "INLAY_PLUG"})


@dataclass
class OperationInputs:
    """Geometry an operation works on, in mm, world (program) coordinates."""

    vertices: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # (N, 3) float64
    triangles: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), np.int32))  # (M, 3) int32
    # Closed outlines, (K, 2) float64 each, or (K, 3) with each point's Z: the 2D operations' depths
    # count down from that plane (cam.outlines.top_z), else from the stock top.
    loops: list[np.ndarray] = field(default_factory=list)
    # What each loop is in the user's terms (cam.fill.LoopSource: object, letter, fill rule), one per
    # loop, or empty: then all loops fill by params["fill_rule"] and errors number them.
    loop_sources: list = field(default_factory=list)
    # Open paths (engraving), (K, 2) or (K, 3) float64 each, like the loops.
    paths: list[np.ndarray] = field(default_factory=list)
    boundary: list[np.ndarray] = field(default_factory=list)  # optional closed XY boundary loops
    stock_min: np.ndarray = field(default_factory=lambda: np.zeros(3))
    stock_max: np.ndarray = field(default_factory=lambda: np.zeros(3))
    # The toolpaths of the enabled operations above this one in the job, in order (the stock
    # as they leave it: cam.rest_stock); empty when this one comes first.
    previous_toolpaths: list[Toolpath] = field(default_factory=list)


@functools.cache
def _engine():
    try:
        import intaglio_native
    except ImportError as exc:  # the wheel is missing or built for another Python
        return None, f"the Intaglio engine could not be loaded ({exc})"
    return intaglio_native, None


@functools.cache
def _strategies():
    """(cam.strategies.STRATEGIES, None), or (None, why they could not be imported)."""
    try:
        from .strategies import STRATEGIES
    except ImportError as exc:  # a module the strategies need (the engine, shapely) is missing
        return None, f"Intaglio's toolpath strategies could not be loaded ({exc})"
    return STRATEGIES, None


def unavailable_reason(kind_id: str) -> str | None:
    """None when the kind can be computed, else a sentence saying why not."""
    kind = KINDS.get(kind_id)
    if kind is None:
        return f"unknown operation kind {kind_id!r}"
    engine, err = _engine()
    if err:
        return err
    missing = [s for s in kind.engine_symbols if not hasattr(engine, s)]
    if missing:
        return (f"{kind.label} is not available in this build: the Intaglio engine lacks "
                f"{', '.join(missing)} (reinstall the extension)")
    return _strategies()[1]


def available_kinds() -> list[str]:
    return [k for k in KINDS if unavailable_reason(k) is None]


def compute(
    kind_id: str,
    inputs: OperationInputs,
    tool: Tool,
    params: dict[str, Any],
    progress: Callable[[float], Any] | None = None,
    cancel: Any = None,
    name: str | None = None,
) -> list[Toolpath]:
    """Compute one operation: its toolpaths in cutting order (module docstring), each named
    part_name(name, part) when a name is given. Raises ValueError naming bad input or an
    unavailable kind, with the operation in front: "operation '<name>': ..." (its kind's label
    when no name is given)."""
    reason = unavailable_reason(kind_id)
    if reason:
        raise ValueError(reason)
    kind = KINDS[kind_id]
    where = f"operation '{name}'" if name else kind.label
    try:
        tool.validate()
        if kind.source == "MESH" and len(inputs.triangles) == 0:
            raise ValueError(f"{kind.label} needs at least one mesh object with faces")
        if kind.source == "CURVE" and not inputs.loops:
            raise ValueError(f"{kind.label} needs at least one closed curve or text outline")
        if kind.source == "PATH" and not (inputs.loops or inputs.paths):
            raise ValueError(f"{kind.label} needs at least one curve or text object")
        toolpaths = _strategies()[0][kind_id](inputs, tool, params, progress, cancel)
    except ValueError as exc:
        message = str(exc)
        if message.startswith(where):
            raise
        raise ValueError(f"{where}: {message}") from None
    # a part that came out empty (a floor with nothing to clear) is no toolpath; the operation's
    # own toolpath stays, empty or not, with its empty_reason
    toolpaths = [tp for tp in toolpaths if tp.passes or not tp.part]
    for tp in toolpaths:
        tp.kind = kind_id
        if name:
            tp.name = part_name(name, tp.part)
    check_flute_reach(toolpaths, inputs, where)
    return toolpaths


def check_flute_reach(toolpaths: list[Toolpath], inputs: OperationInputs, label: str) -> None:
    """ValueError when a pass of any of an operation's toolpaths goes deeper below the stock top
    than its tool's flutes are long (the shank would rub the walls)."""
    hi = np.asarray(inputs.stock_max, dtype=np.float64)
    if not (hi != 0).any() and not (np.asarray(inputs.stock_min) != 0).any():
        return  # no stock box: nothing to measure from
    for tp in toolpaths:
        if not tp.passes:
            continue
        deepest = min(float(p.points[:, 2].min()) for p in tp.passes)
        depth = float(hi[2]) - deepest
        if depth > tp.tool.flute_length + 1e-6:
            raise ValueError(f"{label}: it cuts {depth:g} mm below the stock top, deeper than the "
                             f"{tp.tool.flute_length:g} mm flute length of tool '{tp.tool.name}' (the shank "
                             "would rub): use a longer tool or a shallower depth")
