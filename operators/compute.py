"""Compute the active operation, or all enabled ones, into toolpath curves."""
from __future__ import annotations

import bpy

from ..cam import operations
from ..scene import writers
from . import gather, runner


def _engine_cancelled(exc: BaseException) -> bool:
    try:
        import intaglio_native
        return isinstance(exc, (runner.Cancelled, intaglio_native.Cancelled))
    except ImportError:
        return isinstance(exc, runner.Cancelled)


class _ComputeBase:
    bl_options = {"REGISTER", "UNDO"}
    _timer = None
    _run: runner.BackgroundRun | None = None

    def selected_operations(self, context):
        raise NotImplementedError

    def _prepare(self, context):
        ops = self.selected_operations(context)
        if not ops:
            raise ValueError("there are no enabled operations to compute")
        stock = gather.job_stock(context, ops)
        return [gather.prepare(context, op, stock) for op in ops]

    def _emit(self, context, results):
        for prepared, toolpath in results:
            if toolpath.is_empty():
                self.report({"WARNING"}, f"operation '{prepared.name}' produced no toolpath")
            writers.write_toolpath(context.scene, prepared.name, [p.points for p in toolpath.passes],
                                   [p.linked for p in toolpath.passes])
        total = sum(t.point_count for _, t in results)
        self.report({"INFO"}, f"computed {len(results)} operation(s), {total} points")

    def execute(self, context):
        try:
            prepared = self._prepare(context)
            results = runner.compute_all(prepared)
        except ValueError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        self._emit(context, results)
        return {"FINISHED"}

    def invoke(self, context, event):
        try:
            prepared = self._prepare(context)
        except ValueError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        self._run = runner.BackgroundRun(prepared)
        self._run.start()
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.progress_begin(0, 100)
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def _finish(self, context):
        wm = context.window_manager
        if self._timer is not None:
            wm.event_timer_remove(self._timer)
            self._timer = None
        wm.progress_end()
        context.workspace.status_text_set(None)

    def modal(self, context, event):
        run = self._run
        if event.type == "ESC":
            run.cancel.cancel()
            context.workspace.status_text_set("Intaglio: cancelling...")
            return {"RUNNING_MODAL"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        if not run.done:
            context.window_manager.progress_update(int(run.fraction * 100))
            context.workspace.status_text_set(f"Intaglio: computing {run.fraction * 100:.0f}%  (Esc to cancel)")
            return {"RUNNING_MODAL"}
        self._finish(context)
        if run.error is not None:
            if _engine_cancelled(run.error):
                self.report({"WARNING"}, "computation cancelled; the scene is unchanged")
            elif isinstance(run.error, ValueError):
                self.report({"ERROR"}, str(run.error))
            else:
                print(run.trace)
                self.report({"ERROR"}, f"internal error: {run.error!r} (details in the system console)")
            return {"CANCELLED"}
        self._emit(context, run.results)
        return {"FINISHED"}


class INTAGLIO_OT_compute(_ComputeBase, bpy.types.Operator):
    """Compute the active operation's toolpath"""

    bl_idname = "intaglio.compute"
    bl_label = "Compute"

    @classmethod
    def poll(cls, context):
        job = context.scene.intaglio
        if not (0 <= job.active_operation < len(job.operations)):
            cls.poll_message_set("Add an operation first")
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
        if not any(op.enabled for op in context.scene.intaglio.operations):
            cls.poll_message_set("No enabled operations")
            return False
        return True

    def selected_operations(self, context):
        return [op for op in context.scene.intaglio.operations if op.enabled]


CLASSES = (INTAGLIO_OT_compute, INTAGLIO_OT_compute_all)
