"""What each toolpath was computed from, so that Export never writes a stale one.

A toolpath object keeps the digests of what made it (scene/writers.py MADE_FROM):

- tool: the cutter's shape and size (and a V-carve's floor tool's): kind, diameter, corner
  radius, angle, tip radius, taper, flute length. Its name, number, feeds and spindle speed
  are read when exporting, so changing them never makes a toolpath stale;
- settings: the operation's kind and parameters (properties.IntaglioOperation.params);
- objects: the geometry it was computed on, as the computation saw it (evaluated meshes or
  outlines in world mm, the boundary's loops, the stock box);
- above: the digests of the toolpaths of the enabled operations above it, whose stock it
  started from (mesh kinds only);

and DIGEST, of all four, which the operations below it take as their `above`. Export
recomputes the four from the scene (objects included) and refuses an operation whose
toolpath was made from anything else, naming what changed. The panel marks operations whose
tool or settings changed (cheap enough to check on every redraw; objects are checked on
export).
"""
from __future__ import annotations

import dataclasses
import hashlib
import json

import numpy as np

from ..cam import operations
from ..cam.toolpath import floor_name
from ..scene import writers

# Tool fields that shape the toolpath (the others are read at export).
_SHAPE_FIELDS = ("kind", "diameter", "corner_radius", "angle", "tip_radius", "taper_angle", "flute_length")
PARTS = ("tool", "settings", "objects", "above")
_CHANGED = {
    "tool": "its tool's shape or size changed",
    "settings": "its settings changed",
    "objects": "its objects, boundary or the stock changed",
    "above": "an operation above it was recomputed or changed",
}


def _digest(*chunks) -> str:
    h = hashlib.blake2b(digest_size=12)
    for chunk in chunks:
        if isinstance(chunk, np.ndarray):
            a = np.ascontiguousarray(chunk)
            h.update(f"{a.dtype}{a.shape}".encode())
            h.update(a.tobytes())
        else:
            h.update(json.dumps(chunk, sort_keys=True, default=repr).encode())
    return h.hexdigest()


def tool_digest(tool, floor_tool=None) -> str:
    shapes = [{f: getattr(t, f) for f in _SHAPE_FIELDS} for t in (tool, floor_tool) if t is not None]
    return _digest(shapes)


def settings_digest(kind: str, params: dict) -> str:
    tools = {k for k, v in params.items() if dataclasses.is_dataclass(v)}  # the floor tool: in `tool`
    return _digest(kind, {k: v for k, v in params.items() if k not in tools})


def objects_digest(inputs) -> str:
    arrays = [np.asarray(inputs.vertices, np.float64), np.asarray(inputs.triangles, np.int64)]
    arrays += [np.asarray(a, np.float64) for a in inputs.loops]
    paths = list(getattr(inputs, "paths", []))  # engraving's open paths (none: the digest as before them)
    arrays += [np.asarray(a, np.float64) for a in paths]
    arrays += [np.asarray(a, np.float64) for a in inputs.boundary]
    counts = (len(inputs.loops), len(inputs.boundary)) + ((len(paths),) if paths else ())
    return _digest(*counts, *arrays,
                   np.asarray(inputs.stock_min, np.float64), np.asarray(inputs.stock_max, np.float64))


def own_parts(prepared) -> dict:
    """The tool, settings and objects digests of a gather.PreparedOperation."""
    return {"tool": tool_digest(prepared.tool, prepared.params.get("floor_tool")),
            "settings": settings_digest(prepared.kind, prepared.params),
            "objects": objects_digest(prepared.inputs)}


def stored_digest(scene, name: str) -> str:
    obj = writers.find_toolpath_object(scene, name)
    return "" if obj is None else str(obj.get(writers.DIGEST, ""))


def stamp(scene, prepared: list) -> None:
    """Fill each prepared operation's made_from (the four parts) and digest, in job order: an
    operation above it computed in the same run counts with its new digest."""
    fresh: dict[str, str] = {}
    for p in prepared:
        parts = own_parts(p)
        parts["above"] = _digest([fresh.get(n) or stored_digest(scene, n) for n in p.previous])
        p.made_from = parts
        p.digest = _digest([parts[k] for k in PARTS])
        fresh[p.name] = fresh[floor_name(p.name)] = p.digest


def stale_reason(scene, prepared) -> str | None:
    """Why the toolpath of `prepared` (stamped) is not what the scene would compute now, or None.
    A toolpath from before provenance was kept (no record) is taken as it is."""
    obj = writers.find_toolpath_object(scene, prepared.name)
    made = obj.get(writers.MADE_FROM) if obj is not None else None
    if made is None:
        return None
    changed = [part for part in PARTS if str(made.get(part, "")) != prepared.made_from[part]]
    if not changed:
        return None
    return (f"operation '{prepared.name}' is out of date: {_CHANGED[changed[0]]} since it was computed; "
            "compute it again (Compute All) before exporting")


def looks_stale(job, op) -> bool:
    """The panel's cheap check: has the operation's tool or settings changed since its toolpath
    was computed? (Objects and the operations above are checked on export.)"""
    from .gather import find_tool

    scene = job.id_data
    obj = writers.find_toolpath_object(scene, op.name)
    made = obj.get(writers.MADE_FROM) if obj is not None else None
    tool_item = find_tool(job, op.tool_name)
    if made is None or tool_item is None:
        return False
    floor_kind = op.kind in operations.FLOOR_TOOL_KINDS
    floor_item = find_tool(job, op.floor_tool_name) if floor_kind and op.floor_tool_name else None
    now_tool = tool_digest(tool_item.to_tool(), floor_item.to_tool() if floor_item is not None else None)
    return str(made.get("tool", "")) != now_tool or str(made.get("settings", "")) != settings_digest(op.kind,
                                                                                                    op.params())
