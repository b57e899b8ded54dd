"""`make demo`'s job, run as a user would run it: the zip installed into a
fresh Blender user folder, every available operation computed through the
operators, and the three output files written."""
import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    """`make demo`'s command, once: the output folder and the completed process."""
    import tomllib

    version = tomllib.loads((ROOT / "blender_manifest.toml").read_text())["version"]
    zip_path = ROOT / "dist" / f"intaglio-{version}.zip"
    if not zip_path.exists():
        pytest.fail(f"{zip_path} is missing: run `make dist` (make test does)")
    out_dir = tmp_path_factory.mktemp("demo")
    out = subprocess.run([sys.executable, str(ROOT / "examples" / "demo.py"), "--zip", str(zip_path),
                          "--out", str(out_dir)], capture_output=True, text=True, timeout=1800,
                         env={"PATH": "/usr/bin:/bin", "HOME": str(out_dir)})
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    return out_dir, out


def test_demo_leaves_blend_ngc_and_png(demo_run):
    tmp_path, out = demo_run
    for name in ("demo.blend", "demo.ngc", "demo.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    assert (tmp_path / "demo.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    ngc = (tmp_path / "demo.ngc").read_text()
    assert ngc.startswith("%") and "G21" in ngc and ngc.rstrip().endswith("%")
    assert "from the bundled wheel" in out.stdout
    assert "of machining" in out.stdout  # the export reports its time estimate


def _load(path: Path, name: str):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow  # not yet seen passing: see the issue 13 note; run with `make test PYTEST_ARGS=`
def test_demo_job_is_machinable(demo_run):
    """The demo's G-code replayed in an independent heightmap of the slab (issue 13):
    no flat, ball or tapered tool cuts deeper than its operation's stepdown into what
    earlier moves left, nothing plunges more than 0.5 mm into uncut stock, rapids stay in
    the air, and the carved surface is within 0.1 mm of the relief on >= 95% of it, with
    no gouge."""
    out_dir, _ = demo_run
    demo = _load(ROOT / "examples" / "demo.py", "intaglio_demo_data")
    replay = _load(ROOT / "tests" / "fixtures" / "gcode_replay.py", "gcode_replay")
    surface = _load(ROOT / "tests" / "fixtures" / "replay_surface.py", "replay_surface")
    tools = {number: replay.ToolShape(kind, diameter, **{k: v for k, v in extra.items()
                                                          if k in ("corner_radius", "angle", "tip_radius",
                                                                   "taper_angle")})
             for kind, _, number, diameter, extra in demo.DEMO_TOOLS}
    # Stepdowns: the roughing's own; every other tool at most its diameter (the default);
    # the V-bit's depth is its V-carve's, not a layer's.
    roughing_tool = next(t[2] for t in demo.DEMO_TOOLS if t[1] == demo.DEMO_OPERATIONS[0][2])
    stepdowns = {roughing_tool: demo.DEMO_OPERATIONS[0][3]["rough_stepdown"]}
    lo = np.array(demo.STOCK_CORNER)
    report = replay.check_program((out_dir / "demo.ngc").read_text(), tools, lo, lo + demo.STOCK_SIZE, cell=0.25,
                                  stepdowns=stepdowns)
    v_bit = next(t[2] for t in demo.DEMO_TOOLS if t[0] == "V")
    deep = [k for k in report.over_stepdown() if report.tool[k] != v_bit]
    assert not deep, f"{len(deep)} moves cut deeper than their stepdown, first: {report.describe(deep[0])}"
    plunges = report.plunges(0.5)
    assert not len(plunges), f"{len(plunges)} plunges into uncut stock, first: {report.describe(plunges[0])}"
    touches = report.rapid_touches()
    assert not len(touches), f"{len(touches)} rapids touch material, first: {report.describe(touches[0])}"
    V, T = demo.relief_arrays()
    result = surface.compare_surface(report.heightmap, surface.model_heights(V, T, report.heightmap))
    assert result.gouges == 0, result
    assert result.within >= 0.95, result
