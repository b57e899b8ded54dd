"""The demo job's G-code, for every post, read back by LinuxCNC's own
interpreter (rs274): no errors, and its canonical moves trace the toolpaths
the scene shows within 0.01 mm (the checks of tests/cam/test_gcode_rs274.py);
its grbl program passes grbl 1.1's own parser (tests/fixtures/grbl_parser.py)."""
import importlib
import importlib.util
import shutil
import sys
from pathlib import Path

import bpy
import pytest

ROOT = Path(__file__).resolve().parents[2]

# The demo is now a 365k-point relief job: computing it again in-process and writing and
# reading back four programs takes tens of minutes, so this runs with `make test PYTEST_ARGS=`
# (the same post checks run in CI on the every-kind jobs of tests/cam/test_gcode_rs274.py and
# tests/cam/test_gcode_grbl.py).
pytestmark = pytest.mark.slow


def _load(path: Path, name: str):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def demo_job(addon):
    if shutil.which("rs274") is None:
        pytest.skip("rs274 not installed (apt-get install linuxcnc-uspace; make test does)")
    sys.path.insert(0, str(ROOT / "examples"))
    sys.path.insert(0, str(ROOT))  # the rs274 checks import `cam` from the checkout
    demo = _load(ROOT / "examples" / "demo.py", "intaglio_demo")
    bpy.ops.wm.read_homefile(use_empty=True)
    relief, lettering, plaque = demo.build_scene(bpy)
    planned = demo.setup_job(bpy, relief, lettering, plaque)
    assert len(planned) == len(demo.DEMO_OPERATIONS), planned
    assert bpy.ops.intaglio.compute_all() == {"FINISHED"}
    gather = importlib.import_module(f"{addon.__name__}.operators.gather")
    export = importlib.import_module(f"{addon.__name__}.operators.export")
    job = bpy.context.scene.intaglio
    toolpaths, stock = gather.scene_toolpaths(bpy.context, [op for op in job.operations if op.enabled],
                                              require_feeds=True)
    gcode = importlib.import_module(f"{addon.__name__}.cam.gcode")
    return job, toolpaths, stock, export, gcode


@pytest.mark.parametrize("post", ["linuxcnc", "grbl", "mach3"])
def test_every_post_of_the_demo_job_traces_the_toolpaths(demo_job, post, tmp_path):
    job, toolpaths, stock, export, gcode = demo_job
    checks = _load(ROOT / "tests" / "cam" / "test_gcode_rs274.py", "rs274_checks")
    job.post = post
    settings = export.job_settings(job, stock)
    text, info = gcode.build_program(toolpaths, settings)
    calls = checks.run_rs274(text, tmp_path, checks.tools_of(toolpaths))
    canon = checks.Canon(calls, settings.program_zero, step=0.5)  # every move is still sampled at its ends
    assert canon.units == "CANON_UNITS_MM"
    checks.check_against_job(canon, toolpaths, settings)
    assert info.toolpath_count == len(toolpaths) >= 6


def test_grbl_program_of_the_demo_job_passes_grbls_parser(demo_job, tmp_path):
    job, toolpaths, stock, export, gcode = demo_job
    grbl = _load(ROOT / "tests" / "fixtures" / "grbl_parser.py", "grbl_parser")
    job.post = "grbl"
    text, info = gcode.build_program(toolpaths, export.job_settings(job, stock))
    assert grbl.gvalidate(text, tmp_path) == info.line_count
