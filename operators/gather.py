"""Main-thread gathering of everything an operation needs, from bpy into
plain Python and numpy, so the computation itself never touches bpy."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..cam import operations
from ..cam import stock as cam_stock
from ..cam.operations import OperationInputs
from ..cam.toolpath import Pass, Toolpath, floor_name
from ..cam.tools import Tool
from ..scene import mesh as scene_mesh
from ..scene import outlines as scene_outlines
from ..scene import writers


@dataclass
class PreparedOperation:
    name: str
    kind: str
    inputs: OperationInputs
    tool: Tool
    params: dict
    safe_z: float
    # The enabled operations above this one (names, in order) whose toolpaths are the stock this one
    # starts from, and those of them already in the scene; the runner fills
    # inputs.previous_toolpaths from these and from the ones it computes first.
    previous: list = field(default_factory=list)
    scene_previous: dict = field(default_factory=dict)
    # What the toolpath is made from (operators/provenance.py: stamp fills them on the main thread).
    made_from: dict = field(default_factory=dict)
    digest: str = ""


def find_tool(job, name: str):
    for t in job.tools:
        if t.name == name:
            return t
    return None


def operation_tool(op, tool: Tool) -> Tool:
    """`tool` at the operation's own feeds and spindle speed where it overrides the tool's."""
    return tool.with_feeds(feed=op.feed if op.use_feed else None,
                           plunge_feed=op.plunge_feed if op.use_plunge_feed else None,
                           spindle_rpm=op.spindle_rpm if op.use_spindle_rpm else None)


def source_objects(op) -> list:
    return [s.object for s in op.sources if s.object is not None]


def projection_surface(op):
    """The mesh an ENGRAVE operation projects its paths onto, or None."""
    return op.engrave_surface if op.kind == "ENGRAVE" else None


def job_objects(op) -> list:
    """The objects an operation machines: its sources and its projection surface (the stock
    holds both)."""
    surface = projection_surface(op)
    return source_objects(op) + ([surface] if surface is not None else [])


def job_stock(context, ops) -> tuple[np.ndarray, np.ndarray]:
    """Stock box (min, max) in mm: explicit, or the bounds of the objects of the job's enabled
    operations and of `ops` plus the margin (the job's stock, whichever operations are computed:
    one operation computed alone starts from the same slab as in Compute All and Export)."""
    job = context.scene.intaglio
    if job.stock_mode == "EXPLICIT":
        return cam_stock.explicit_stock(job.stock_origin, job.stock_size)
    objects = {o.name: o for op in [*(op for op in job.operations if op.enabled), *ops] for o in job_objects(op)}
    if not objects:
        raise ValueError("the stock is taken from the operations' objects, but no operation has any objects")
    lo, hi = scene_mesh.world_bounds_mm(list(objects.values()), context.evaluated_depsgraph_get(), context.scene)
    return cam_stock.stock_around(lo, hi, job.stock_margin)


def prepare(context, op, stock: tuple[np.ndarray, np.ndarray], read_previous: bool = True) -> PreparedOperation:
    """Read one operation's settings and geometry (and, with read_previous, the toolpaths above
    it from the scene; without, only their names). Raises ValueError naming the problem."""
    job = context.scene.intaglio
    label = f"operation '{op.name}'"
    reason = operations.unavailable_reason(op.kind)
    if reason:
        raise ValueError(f"{label}: {reason}")
    kind = operations.KINDS[op.kind]
    tool_item = find_tool(job, op.tool_name)
    if tool_item is None:
        if not op.tool_name:
            raise ValueError(f"{label} has no tool: pick one from the tool library")
        raise ValueError(f"{label} uses tool '{op.tool_name}', which is not in the tool library")
    tool = tool_item.to_tool()
    try:
        tool.validate()
    except ValueError as exc:
        raise ValueError(f"{label}: {exc}") from None
    objects = source_objects(op)
    if not objects:
        raise ValueError(f"{label} has no objects: select some and press 'Set from Selection'")
    depsgraph = context.evaluated_depsgraph_get()
    inputs = OperationInputs(stock_min=stock[0], stock_max=stock[1])
    try:
        if kind.source == "MESH":
            inputs.vertices, inputs.triangles = scene_mesh.mesh_arrays(objects, depsgraph, context.scene)
            if len(inputs.triangles) == 0:
                raise ValueError("its mesh objects have no faces")
        elif kind.source == "PATH":
            inputs.paths, inputs.loops = scene_outlines.outline_paths(objects, depsgraph, context.scene,
                                                                      tolerance=op.tolerance, with_z=True)
            _gather_projection(inputs, projection_surface(op), depsgraph, context.scene)
        else:
            # With each point's Z: the 2D operations' depths count from the outlines' own plane.
            inputs.loops, inputs.loop_sources = scene_outlines.outline_loops_and_sources(
                objects, depsgraph, context.scene, tolerance=op.tolerance, with_z=True, fill_rule=op.fill_rule)
        if op.boundary is not None:
            inputs.boundary = scene_outlines.outline_loops([op.boundary], depsgraph, context.scene,
                                                           tolerance=op.tolerance)
        elif kind.source == "MESH" and op.kind != "ROUGHING":  # roughing clears the whole stock box
            inputs.boundary = cam_stock.default_boundary(inputs.vertices, job.stock_margin, stock)
    except ValueError as exc:
        raise ValueError(f"{label}: {exc}") from None
    params = op.params()
    if op.kind in operations.FLOOR_TOOL_KINDS and op.floor_tool_name:
        floor_item = find_tool(job, op.floor_tool_name)
        if floor_item is None:
            raise ValueError(f"{label}: floor tool '{op.floor_tool_name}' is not in the tool library")
        params["floor_tool"] = floor_item.to_tool()
    prepared = PreparedOperation(name=op.name, kind=op.kind, inputs=inputs, tool=tool, params=params,
                                 safe_z=float(stock[1][2] + job.safe_z))
    if kind.source == "MESH":  # the depth-aware kinds start from the stock the operations above leave
        prepared.previous = previous_names(context, op)
        if read_previous:
            prepared.scene_previous = previous_toolpaths(context, prepared.previous, stock)
    return prepared


def _gather_projection(inputs: OperationInputs, surface, depsgraph, scene) -> None:
    """The projection surface's triangles into inputs (world mm), ValueError naming it when it
    has none."""
    if surface is None:
        return
    if surface.type != "MESH":
        raise ValueError(f"the projection surface '{surface.name}' is not a mesh object")
    inputs.vertices, inputs.triangles = scene_mesh.mesh_arrays([surface], depsgraph, scene)
    if len(inputs.triangles) == 0:
        raise ValueError(f"the projection surface '{surface.name}' has no faces")


def previous_names(context, op) -> list[str]:
    """The toolpath names of the enabled operations above `op`, in order (a V-carve's floor,
    when it has one, before the V-carve)."""
    names = []
    for other in context.scene.intaglio.operations:
        if other == op:
            break
        if other.enabled:
            if writers.find_toolpath_object(context.scene, floor_name(other.name)) is not None:
                names.append(floor_name(other.name))
            names.append(other.name)
    return names


def previous_toolpaths(context, names: list[str], stock) -> dict:
    """{name: Toolpath} of those of `names` whose toolpath objects exist in the scene."""
    job = context.scene.intaglio
    owners = {}  # toolpath name -> (operation, is its floor)
    for op in job.operations:
        owners[op.name], owners[floor_name(op.name)] = (op, False), (op, True)
    found = {}
    for name in names:
        obj = writers.find_toolpath_object(context.scene, name)
        if obj is None or name not in owners:
            continue
        other, floor = owners[name]
        item = (find_tool(job, other.floor_tool_name) if floor else None) or find_tool(job, other.tool_name)
        if item is not None:
            found[name] = Toolpath(name=name, tool=item.to_tool(), kind=other.kind,
                                   safe_z=float(stock[1][2] + job.safe_z), passes=_scene_passes(context.scene, obj))
    return found


def scene_toolpaths(context, ops, require_feeds: bool = False) -> tuple[list[Toolpath], tuple]:
    """The operations' toolpaths as the scene shows them (user edits included), and the stock.

    Raises ValueError naming the operation without a toolpath or with a bad tool.
    """
    job = context.scene.intaglio
    stock = job_stock(context, ops)
    toolpaths = []
    for op in ops:
        obj = writers.find_toolpath_object(context.scene, op.name)
        if obj is None:
            raise ValueError(f"operation '{op.name}' has no toolpath yet: compute it first")
        tool_item = find_tool(job, op.tool_name)
        if tool_item is None:
            raise ValueError(f"operation '{op.name}' uses tool '{op.tool_name}', which is not in the tool library")
        tool = operation_tool(op, tool_item.to_tool())  # the floor tool below keeps its own feeds
        tool.validate()
        if require_feeds:
            try:
                tool.validate_feeds()
            except ValueError as exc:
                raise ValueError(f"operation '{op.name}': {exc}") from None
        safe_z = float(stock[1][2] + job.safe_z)
        floor_obj = writers.find_toolpath_object(context.scene, floor_name(op.name))
        if floor_obj is not None:  # a V-carve's floor, cleared by its flat tool before the V-bit cuts the walls
            floor_item = find_tool(job, op.floor_tool_name)
            floor_tool = floor_item.to_tool() if floor_item is not None else tool
            floor_tool.validate()
            if require_feeds:
                floor_tool.validate_feeds()
            toolpaths.append(Toolpath(name=floor_name(op.name), tool=floor_tool, safe_z=safe_z, kind=op.kind,
                                      passes=_scene_passes(context.scene, floor_obj)))
        toolpaths.append(Toolpath(name=op.name, tool=tool, passes=_scene_passes(context.scene, obj), safe_z=safe_z,
                                  kind=op.kind))
    return toolpaths, stock


def _scene_passes(scene, obj) -> list[Pass]:
    return [Pass(points, linked, entry_top) for points, linked, entry_top in writers.read_toolpath_passes(scene, obj)
            if len(points)]
