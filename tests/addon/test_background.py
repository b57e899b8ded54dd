"""The worker-thread path that invoke() uses: same result as execute(), and
Esc (the cancel flag) stops the engine and leaves the scene unchanged."""
import importlib
import time

import bpy
import numpy as np
import pytest


@pytest.fixture
def modules(addon):
    return (importlib.import_module(f"{addon.__name__}.operators.gather"),
            importlib.import_module(f"{addon.__name__}.operators.runner"))


def _prepared(scene, run_op, gather, stepover, sampling):
    scene.unit_settings.scale_length = 0.001
    bpy.ops.mesh.primitive_uv_sphere_add(radius=20.0, segments=48, ring_count=24)
    run_op("tool_add", kind="BALL")
    scene.intaglio.tools[0].flute_length = 45.0  # down the 40 mm tall sphere's sides
    run_op("operation_add", kind="RASTER")
    op = scene.intaglio.operations[0]
    op.stepover, op.sampling = stepover, sampling
    stock = gather.job_stock(bpy.context, [op])
    return [gather.prepare(bpy.context, op, stock)]


def test_worker_thread_gives_the_synchronous_result(scene, run_op, modules):
    gather, runner = modules
    prepared = _prepared(scene, run_op, gather, stepover=2.0, sampling=1.0)
    sync = runner.compute_all(prepared)
    seen = []
    run = runner.BackgroundRun(lambda progress, cancel: runner.compute_all(prepared, progress, cancel))
    run._progress = seen.append  # record what the status bar would show
    run.start()
    run.join(120)
    assert run.done and run.error is None, run.trace
    (_, [a]), (_, [b]) = sync[0], run.results[0]
    assert len(a.passes) == len(b.passes) > 10
    for pa, pb in zip(a.passes, b.passes):
        np.testing.assert_array_equal(pa.points, pb.points)
    assert seen and seen[-1] == 1.0 and all(0.0 <= f <= 1.0 for f in seen)


def test_cancel_stops_the_worker(scene, run_op, modules):
    gather, runner = modules
    prepared = _prepared(scene, run_op, gather, stepover=0.02, sampling=0.02)  # minutes of work if not stopped
    before = sorted(o.name for o in bpy.data.objects)
    run = runner.BackgroundRun(lambda progress, cancel: runner.compute_all(prepared, progress, cancel))
    run.start()
    time.sleep(0.3)
    t0 = time.monotonic()
    run.cancel.cancel()
    run.join(60)
    assert run.done, "the worker did not stop after cancel"
    assert time.monotonic() - t0 < 30
    import intaglio_native

    assert isinstance(run.error, (runner.Cancelled, intaglio_native.Cancelled)), run.trace
    assert sorted(o.name for o in bpy.data.objects) == before
