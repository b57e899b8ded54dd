"""Machining time estimates in the scene: made after Compute, read by the panels.

After Compute, each operation's toolpaths are built as Export would write them
alone (cam/gcode.py, read back from the scene as export reads them); the
time parts of each toolpath (cam.estimate.Motion) are kept on its toolpath
object and its rapids drawn beside it (scene/writers.py). The panels apply the
job's current rapid rate and tool change time to them. After Export, the
written program's line count and estimate are kept on the scene.
"""
from __future__ import annotations

import os

from ..cam.estimate import Motion, travel_length
from ..cam.toolpath import floor_name
from ..scene import writers
from . import gather

LAST_EXPORT = "intaglio_last_export"  # scene custom property: what the last Export wrote


def refresh(context, operation_name: str) -> str | None:
    """Estimate the operation's computed toolpaths and draw their rapids; None, or why not (an
    empty toolpath has neither, and no reason is given: Compute says it is empty)."""
    from ..cam import gcode
    from .export import job_settings

    scene = context.scene
    job = scene.intaglio
    op = job.operations.get(operation_name)
    objects = [o for o in (writers.find_toolpath_object(scene, floor_name(operation_name)),
                           writers.find_toolpath_object(scene, operation_name)) if o is not None]
    for obj in objects:
        if writers.ESTIMATE in obj:
            del obj[writers.ESTIMATE]
        writers.write_rapids(scene, obj, [])
    if op is None or not objects:
        return None
    try:
        toolpaths, stock = gather.scene_toolpaths(context, [op], require_feeds=True)
        if not any(tp.passes for tp in toolpaths):
            return None
        info = gcode.build_program(toolpaths, job_settings(job, stock))[1]
    except ValueError as exc:
        return f"no time estimate or rapids for operation '{operation_name}': {exc}"
    for part in info.parts:
        obj = writers.find_toolpath_object(scene, part.name)
        obj[writers.ESTIMATE] = {**part.motion.as_dict(), "entry": [float(v) for v in part.entry],
                                 "exit": [float(v) for v in part.exit]}
        writers.write_rapids(scene, obj, part.rapids)
    return None


def _toolpath_objects(scene, op) -> list:
    """(object, tool name) of the operation's toolpaths in export order (a V-carve's floor first)."""
    out = []
    floor = writers.find_toolpath_object(scene, floor_name(op.name))
    if floor is not None:
        out.append((floor, op.floor_tool_name or op.tool_name))
    main = writers.find_toolpath_object(scene, op.name)
    if main is not None:
        out.append((main, op.tool_name))
    return out


def operation_motion(scene, op) -> Motion | None:
    """The time parts of the operation's toolpaths exported alone, or None when none has an
    estimate (not computed, empty, or computed before estimates)."""
    parts = [Motion.from_dict(obj[writers.ESTIMATE]) for obj, _ in _toolpath_objects(scene, op)
             if writers.ESTIMATE in obj]
    return sum(parts, Motion()) if parts else None


def operation_minutes(scene, op) -> float | None:
    job = scene.intaglio
    motion = operation_motion(scene, op)
    return None if motion is None else motion.minutes(job.rapid_rate, job.tool_change_time)


def job_minutes(scene) -> tuple[float, int, list[str]]:
    """(minutes, tool changes, names of enabled operations without an estimate) for the enabled
    operations' estimates in job order, as Export joins them: the rapid from one operation's
    exit to the next one's entry, and a tool change where the next one's tool is not the one
    loaded."""
    job = scene.intaglio
    total, last, missing = Motion(), None, []  # last: (exit, tool) of the operation before
    for op in job.operations:
        if not op.enabled:
            continue
        shown = [(obj[writers.ESTIMATE], tool) for obj, tool in _toolpath_objects(scene, op)
                 if writers.ESTIMATE in obj]
        if not shown:
            missing.append(op.name)
            continue
        total = total + sum((Motion.from_dict(values) for values, _ in shown), Motion())
        (first, tool), (final, final_tool) = shown[0], shown[-1]
        if last is not None:
            total.rapid_length += travel_length(last[0], first["entry"])
            total.tool_changes += int(tool != last[1])
        last = (final["exit"], final_tool)
    return total.minutes(job.rapid_rate, job.tool_change_time), total.tool_changes, missing


def remember_export(scene, path: str, info) -> None:
    scene[LAST_EXPORT] = {"file": os.path.basename(path), "lines": int(info.line_count),
                          "minutes": float(info.machining_time), "tool_changes": int(info.tool_changes)}


def last_export(scene) -> dict | None:
    """{"file", "lines", "minutes", "tool_changes"} of the last Export, or None."""
    value = scene.get(LAST_EXPORT)
    return None if value is None else value.to_dict()
