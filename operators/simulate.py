"""Simulate the stock removal of the job's toolpaths into a mesh object
coloured by its deviation from the model."""
from __future__ import annotations

import bpy
import numpy as np

from ..cam import simulate
from ..scene import mesh as scene_mesh
from ..scene import writers
from . import gather
from .lists import has_enabled_operations
from .background import BackgroundOperator, not_busy

STOCK_OBJECT = "Stock (simulated)"


def deviation_colours(deviation: np.ndarray, tolerance: float) -> np.ndarray:
    """RGB per vertex: blue where the model is gouged, green on target, yellow to red for material left."""
    d = np.asarray(deviation, dtype=np.float64)
    rgb = np.empty((len(d), 3))
    rgb[:] = (0.2, 0.75, 0.3)  # on target
    over = d > tolerance
    t = np.clip((d[over] - tolerance) / max(10 * tolerance, 1e-9), 0.0, 1.0)[:, None]
    rgb[over] = (1 - t) * np.array([0.95, 0.85, 0.2]) + t * np.array([0.85, 0.15, 0.1])
    rgb[d < -tolerance] = (0.15, 0.3, 0.95)  # gouge
    rgb[~np.isfinite(d)] = (0.6, 0.6, 0.6)  # no model near
    return rgb


class INTAGLIO_OT_simulate(BackgroundOperator, bpy.types.Operator):
    """Simulate the stock removal of the computed toolpaths"""

    bl_idname = "intaglio.simulate"
    bl_label = "Simulate"
    busy_text = "simulating"

    @classmethod
    def poll(cls, context):
        return not_busy(cls) and has_enabled_operations(cls, context, "No enabled operations to simulate")

    def prepare(self, context):
        job = context.scene.intaglio
        if job.sim_scope == "ACTIVE":
            if not (0 <= job.active_operation < len(job.operations)):
                raise ValueError("no active operation to simulate")
            ops = [job.operations[job.active_operation]]
        else:
            ops = [op for op in job.operations if op.enabled]
        if not ops:
            raise ValueError("there are no enabled operations to simulate")
        toolpaths, stock = gather.scene_toolpaths(context, ops)
        if not any(tp.passes for tp in toolpaths):
            raise ValueError("the toolpaths are empty: nothing to simulate")
        lo, hi = stock
        method, resolution, simplify, tolerance = job.sim_method, job.sim_resolution, job.sim_simplify, job.sim_tolerance
        if method == "FAST":
            simulate.check_resolution(lo, hi, resolution)  # before any work: the scene stays as it is
        models = [o for op in ops for o in gather.source_objects(op) if o.type == "MESH"]
        model = scene_mesh.mesh_arrays(list({o.name: o for o in models}.values()),
                                       context.evaluated_depsgraph_get(), context.scene) if models else None

        def work(progress, cancel):
            v, t, deviation = simulate.simulate_job(lo, hi, toolpaths, method, resolution, simplify, model,
                                                    progress, cancel.token if cancel is not None else None)
            return v, t, None if deviation is None else deviation_colours(deviation, tolerance)

        return work, self.emit

    def emit(self, context, result):
        v, t, colours = result
        obj = writers.write_mesh(context.scene, STOCK_OBJECT, v, t, point_colors=colours)
        if colours is not None:
            writers.show_point_colours(context.scene, obj, "deviation")
        self.report({"INFO"}, f"simulated stock: {len(t)} triangles")


CLASSES = (INTAGLIO_OT_simulate,)
