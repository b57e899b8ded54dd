"""`make demo`'s job, run as a user would run it: the zip installed into a
fresh Blender user folder, every available operation computed through the
operators, and the three output files written."""
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_demo_leaves_blend_ngc_and_png(tmp_path):
    import tomllib

    version = tomllib.loads((ROOT / "blender_manifest.toml").read_text())["version"]
    zip_path = ROOT / "dist" / f"intaglio-{version}.zip"
    if not zip_path.exists():
        pytest.fail(f"{zip_path} is missing: run `make dist` (make test does)")
    out = subprocess.run([sys.executable, str(ROOT / "examples" / "demo.py"), "--zip", str(zip_path),
                          "--out", str(tmp_path)], capture_output=True, text=True, timeout=900,
                         env={"PATH": "/usr/bin:/bin", "HOME": str(tmp_path)})
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    for name in ("demo.blend", "demo.ngc", "demo.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    assert (tmp_path / "demo.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    ngc = (tmp_path / "demo.ngc").read_text()
    assert ngc.startswith("%") and "G21" in ngc and ngc.rstrip().endswith("%")
    assert "from the bundled wheel" in out.stdout
