"""Each operation kind's strategy, the function that computes it (bpy-free; needs the engine).

    STRATEGIES[kind_id](inputs, tool, params, progress=None, cancel=None) -> list[Toolpath]

The operation's toolpaths in cutting order, one per tool (cam.toolpath): every kind makes
one but the V-carve kinds, which make the floor tool's floor clearing first when
params["floor_tool"] gives one. cam.operations describes the kinds without importing the
engine (the add-on lists them even when the engine cannot load) and its compute() is the
entry point: it checks the inputs, imports this module and calls the kind's strategy.
"""
from __future__ import annotations

from typing import Any, Callable

from . import engrave, inlay, pencil, pocket, profile, raster, rest, roughing, steep_shallow, vcarve, waterline
from .toolpath import Toolpath
from .tools import Tool

Strategy = Callable[..., list[Toolpath]]


def _one(operation: Callable[..., Toolpath]) -> Strategy:
    """A strategy that makes one toolpath, as one that makes the list."""
    def strategy(inputs: Any, tool: Tool, params: dict[str, Any], progress=None, cancel=None) -> list[Toolpath]:
        return [operation(inputs, tool, params, progress, cancel)]

    strategy.__name__ = operation.__name__
    return strategy


STRATEGIES: dict[str, Strategy] = {
    "RASTER": _one(raster.raster_operation),
    "WATERLINE": _one(waterline.waterline_operation),
    "STEEP_SHALLOW": _one(steep_shallow.steep_shallow_operation),
    "PROFILE": _one(profile.profile_operation),
    "POCKET": _one(pocket.pocket_operation),
    "VCARVE": vcarve.vcarve_operation,
    "ROUGHING": _one(roughing.roughing_operation),
    "REST": _one(rest.rest_operation),
    "PENCIL": _one(pencil.pencil_operation),
    "ENGRAVE": _one(engrave.engrave_operation),
    "INLAY_POCKET": inlay.inlay_pocket_operation,
    "INLAY_PLUG": inlay.inlay_plug_operation,
}
