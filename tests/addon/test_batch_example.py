"""examples/batch_job.py, run as a batch user would: STL in, G-code out."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


def write_stl(path: Path, vertices: np.ndarray, triangles: np.ndarray) -> None:
    tri = vertices[triangles]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1)[:, None]
    rec = np.zeros(len(triangles), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    rec["n"], rec["v"] = n, tri
    path.write_bytes(b"\0" * 80 + np.uint32(len(triangles)).tobytes() + rec.tobytes())


def test_batch_job_from_stl(tmp_path):
    import tomllib

    sys.path.insert(0, str(ROOT / "examples"))
    from demo import relief_arrays

    version = tomllib.loads((ROOT / "blender_manifest.toml").read_text())["version"]
    zip_path = ROOT / "dist" / f"intaglio-{version}.zip"
    if not zip_path.exists():
        pytest.fail(f"{zip_path} is missing: run `make dist` (make test does)")
    stl = tmp_path / "relief.stl"
    v, t = relief_arrays(40.0, 30.0, 1.0, 5.0)
    write_stl(stl, v, t)
    out = tmp_path / "out" / "job.nc"
    run = subprocess.run([sys.executable, str(ROOT / "examples" / "batch_job.py"), "--zip", str(zip_path),
                          "--stl", str(stl), "--text", "Ok", "--post", "grbl", "--stepover", "1.0",
                          "--out", str(out)], capture_output=True, text=True, timeout=600,
                         env={"PATH": "/usr/bin:/bin", "HOME": str(tmp_path)})
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    text = out.read_text()
    assert "G21" in text and "M6" not in text  # grbl: no tool changer words
    xs = [float(w[1:]) for line in text.splitlines() if not line.startswith("(")
          for w in line.split() if w.startswith("X")]
    assert min(xs) >= -3.5 and max(xs) <= 43.5  # within the relief plus the stock margin and tool radius
    assert out.with_suffix(".blend").stat().st_size > 0
