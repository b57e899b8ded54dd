"""Editing the tool library and the operation list."""
from __future__ import annotations

import bpy
from bpy.props import EnumProperty

from ..cam import operations
from ..cam.toolpath import floor_name
from ..properties import CUTTER_ITEMS, KIND_ITEMS, unique_name
from ..scene import writers


def has_active(cls, items, index: int, message: str, empty: str | None = None) -> bool:
    """poll() helper: is `index` a valid item of `items`? Otherwise say why the action is greyed out
    (`empty`, if given, when there are no items at all)."""
    if 0 <= index < len(items):
        return True
    cls.poll_message_set(empty if empty and not len(items) else message)
    return False


def has_enabled_operations(cls, context, message: str) -> bool:
    """poll() helper for job-wide actions."""
    if any(op.enabled for op in context.scene.intaglio.operations):
        return True
    cls.poll_message_set(message)
    return False


class _OnActiveOperation:
    """Operators on the active operation: greyed out, saying why, when there is none."""

    @classmethod
    def poll(cls, context):
        job = context.scene.intaglio
        return has_active(cls, job.operations, job.active_operation, "No operation selected",
                          "The job has no operations yet")


class INTAGLIO_OT_tool_add(bpy.types.Operator):
    """Add a tool to the job's tool library"""

    bl_idname = "intaglio.tool_add"
    bl_label = "Add Tool"
    bl_options = {"REGISTER", "UNDO"}

    kind: EnumProperty(name="Cutter", items=CUTTER_ITEMS, default="FLAT")

    def execute(self, context):
        job = context.scene.intaglio
        tool = job.tools.add()
        label = dict((k, name) for k, name, _ in CUTTER_ITEMS)[self.kind]
        default_name = {"V": "V-bit 90°", "TAPERED": "Tapered Ball 6 mm r0.25 5°"}.get(self.kind, f"{label} 6 mm")
        tool.name = unique_name(job.tools, default_name)
        tool.kind = self.kind
        tool.number = max((t.number for t in job.tools), default=0) + (1 if len(job.tools) > 1 else 0)
        job.active_tool = len(job.tools) - 1
        return {"FINISHED"}


class INTAGLIO_OT_tool_remove(bpy.types.Operator):
    """Remove the active tool from the library"""

    bl_idname = "intaglio.tool_remove"
    bl_label = "Remove Tool"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        job = context.scene.intaglio
        return has_active(cls, job.tools, job.active_tool, "No tool selected", "The file has no tools yet")

    def execute(self, context):
        job = context.scene.intaglio
        name = job.tools[job.active_tool].name
        users = [op.name for op in job.operations if op.tool_name == name]
        if users:
            self.report({"ERROR"}, f"tool '{name}' is used by {', '.join(users)}; pick another tool there first")
            return {"CANCELLED"}
        job.tools.remove(job.active_tool)
        job.active_tool = min(job.active_tool, len(job.tools) - 1)
        return {"FINISHED"}


class INTAGLIO_OT_operation_add(bpy.types.Operator):
    """Add an operation using the selected objects"""

    bl_idname = "intaglio.operation_add"
    bl_label = "Add Operation"
    bl_options = {"REGISTER", "UNDO"}

    kind: EnumProperty(name="Kind", items=KIND_ITEMS)

    def execute(self, context):
        job = context.scene.intaglio
        kind = operations.KINDS[self.kind]
        op = job.operations.add()
        op.kind = self.kind
        op.name = unique_name(job.operations, kind.label)
        wanted = {"MESH"} if kind.source == "MESH" else {"CURVE", "FONT"}
        for obj in context.selected_objects:
            if obj.type in wanted:
                op.sources.add().object = obj
        if job.tools:
            op.tool_name = job.tools[max(0, min(job.active_tool, len(job.tools) - 1))].name
        job.active_operation = len(job.operations) - 1
        reason = operations.unavailable_reason(self.kind)
        if reason:
            self.report({"WARNING"}, reason)
        return {"FINISHED"}


class INTAGLIO_OT_operation_duplicate(_OnActiveOperation, bpy.types.Operator):
    """Add a copy of the active operation below it (same kind, objects, tool and settings; not computed)"""

    bl_idname = "intaglio.operation_duplicate"
    bl_label = "Duplicate Operation"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        job = context.scene.intaglio
        src = job.operations[job.active_operation]
        op = job.operations.add()
        for prop in src.bl_rna.properties:
            key = prop.identifier
            if key in {"rna_type", "name", "prev_name", "sources"} or prop.is_readonly:
                continue
            setattr(op, key, getattr(src, key))
        for s in src.sources:
            op.sources.add().object = s.object
        op.name = unique_name(job.operations, src.name)
        job.operations.move(len(job.operations) - 1, job.active_operation + 1)
        job.active_operation += 1
        return {"FINISHED"}


class INTAGLIO_OT_operation_remove(_OnActiveOperation, bpy.types.Operator):
    """Remove the active operation and its toolpath"""

    bl_idname = "intaglio.operation_remove"
    bl_label = "Remove Operation"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        job = context.scene.intaglio
        name = job.operations[job.active_operation].name
        for shown in (name, floor_name(name)):
            writers.remove_toolpath(context.scene, shown)
        job.operations.remove(job.active_operation)
        job.active_operation = max(0, min(job.active_operation, len(job.operations) - 1))
        return {"FINISHED"}


class INTAGLIO_OT_operation_move(_OnActiveOperation, bpy.types.Operator):
    """Move the active operation up or down in the machining order"""

    bl_idname = "intaglio.operation_move"
    bl_label = "Move Operation"
    bl_options = {"REGISTER", "UNDO"}

    direction: EnumProperty(items=[("UP", "Up", "Earlier in the machining order"),
                                   ("DOWN", "Down", "Later in the machining order")])

    @classmethod
    def poll(cls, context):
        job = context.scene.intaglio
        if len(job.operations) < 2:
            cls.poll_message_set("Needs at least two operations")
            return False
        return True

    def execute(self, context):
        job = context.scene.intaglio
        i = job.active_operation
        j = i - 1 if self.direction == "UP" else i + 1
        if not (0 <= j < len(job.operations)):
            return {"CANCELLED"}
        job.operations.move(i, j)
        job.active_operation = j
        return {"FINISHED"}


class INTAGLIO_OT_sources_from_selection(_OnActiveOperation, bpy.types.Operator):
    """Use the selected objects as the active operation's sources"""

    bl_idname = "intaglio.sources_from_selection"
    bl_label = "Set from Selection"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        job = context.scene.intaglio
        op = job.operations[job.active_operation]
        kind = operations.KINDS[op.kind]
        wanted = {"MESH"} if kind.source == "MESH" else {"CURVE", "FONT"}
        selected = list(context.selected_objects)
        if not selected:
            self.report({"ERROR"}, "nothing is selected: select the objects to machine first")
            return {"CANCELLED"}
        bad = [o.name for o in selected if o.type not in wanted]
        if bad:
            what = "mesh" if kind.source == "MESH" else "curve or text"
            self.report({"ERROR"}, f"{kind.label} needs {what} objects; not usable: {', '.join(bad)}")
            return {"CANCELLED"}
        op.sources.clear()
        for obj in selected:
            op.sources.add().object = obj
        return {"FINISHED"}


class INTAGLIO_OT_stock_fit(bpy.types.Operator):
    """Set an explicit stock box from the selected objects' bounds plus the margin"""

    bl_idname = "intaglio.stock_fit"
    bl_label = "Fit Stock to Selection"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        if context.selected_objects:
            return True
        cls.poll_message_set("Select the objects the stock should enclose")
        return False

    def execute(self, context):
        from ..cam.stock import stock_around
        from ..scene import mesh as scene_mesh

        objects = list(context.selected_objects)
        if not objects:
            self.report({"ERROR"}, "nothing is selected: select the objects the stock should enclose")
            return {"CANCELLED"}
        job = context.scene.intaglio
        lo, hi = scene_mesh.world_bounds_mm(objects, context.evaluated_depsgraph_get(), context.scene)
        lo, hi = stock_around(lo, hi, job.stock_margin)  # the rule of the stock taken from the objects
        job.stock_mode = "EXPLICIT"
        job.stock_origin = tuple(lo)
        job.stock_size = tuple(hi - lo)
        return {"FINISHED"}


CLASSES = (INTAGLIO_OT_tool_add, INTAGLIO_OT_tool_remove, INTAGLIO_OT_operation_add, INTAGLIO_OT_operation_duplicate,
           INTAGLIO_OT_operation_remove, INTAGLIO_OT_operation_move, INTAGLIO_OT_sources_from_selection, INTAGLIO_OT_stock_fit)
