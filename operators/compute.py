"""Compute the active operation, or all enabled ones, into toolpath curves (with their rapids
and time estimates: operators/estimates.py). One compute runs at a time."""
from __future__ import annotations

import bpy

from ..cam import operations
from ..cam.toolpath import PARTS, part_name
from ..scene import writers
from . import estimates, gather, provenance, runner
from .background import BackgroundOperator, not_busy
from .lists import has_active, has_enabled_operations


class _ComputeBase(BackgroundOperator):
    busy_text = "computing"

    def selected_operations(self, context):
        raise NotImplementedError

    def prepare(self, context):
        ops = self.selected_operations(context)
        if not ops:
            raise ValueError("there are no enabled operations to compute")
        stock = gather.job_stock(context, ops)
        prepared = [gather.prepare(context, op, stock) for op in ops]
        provenance.stamp(context.scene, prepared)
        return (lambda progress, cancel: runner.compute_all(prepared, progress, cancel)), self.emit

    def emit(self, context, results):
        for prepared, toolpaths in results:
            own = toolpaths[-1]  # the operation's own toolpath comes last (a V-carve's floor first)
            if own.is_empty():
                why = f": {own.empty_reason}" if own.empty_reason else ""
                self.report({"WARNING"}, f"operation '{prepared.name}' produced no toolpath{why}")
            for tp in toolpaths:
                writers.write_toolpath(context.scene, tp.name, [p.points for p in tp.passes],
                                       [p.linked for p in tp.passes], [p.entry_top for p in tp.passes],
                                       made_from=prepared.made_from, digest=prepared.digest)
            written = {tp.name for tp in toolpaths}
            for part in PARTS:  # a part this run did not make (the floor tool was removed) goes
                if part_name(prepared.name, part) not in written:
                    writers.remove_toolpath(context.scene, part_name(prepared.name, part))
            why = estimates.refresh(context, prepared.name)
            if why:
                self.report({"WARNING"}, why)
        total = sum(t.point_count for _, tps in results for t in tps)
        self.report({"INFO"}, f"computed {len(results)} operation(s), {total} points")


class INTAGLIO_OT_compute(_ComputeBase, bpy.types.Operator):
    """Compute the active operation's toolpath"""

    bl_idname = "intaglio.compute"
    bl_label = "Compute"

    @classmethod
    def poll(cls, context):
        job = context.scene.intaglio
        if not not_busy(cls):
            return False
        if not has_active(cls, job.operations, job.active_operation, "Add an operation first"):
            return False
        op = job.operations[job.active_operation]
        reason = operations.unavailable_reason(op.kind)
        if reason:
            cls.poll_message_set(reason)
            return False
        return True

    def selected_operations(self, context):
        job = context.scene.intaglio
        return [job.operations[job.active_operation]]


class INTAGLIO_OT_compute_all(_ComputeBase, bpy.types.Operator):
    """Compute every enabled operation's toolpath"""

    bl_idname = "intaglio.compute_all"
    bl_label = "Compute All"

    @classmethod
    def poll(cls, context):
        return not_busy(cls) and has_enabled_operations(cls, context, "No enabled operations")

    def selected_operations(self, context):
        return [op for op in context.scene.intaglio.operations if op.enabled]


CLASSES = (INTAGLIO_OT_compute, INTAGLIO_OT_compute_all)
