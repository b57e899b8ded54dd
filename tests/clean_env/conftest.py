"""Clean Blender environments for the extension zip: virtual environments with
nothing but the PyPI `bpy` module and the numpy it asks for (no manifold3d, no
engine, none of the development venv), one per Blender the zip claims.

They are cached outside the checkout, in
${XDG_CACHE_HOME:-~/.cache}/intaglio/envs/bpy-<version>-py<python>, and reused
while their `.complete` marker is there (delete the folder to rebuild one); the
bpy wheels themselves are kept beside them in intaglio/wheelhouse, which the
Makefile's venv rule shares.
The Pythons come from INTAGLIO_PYTHON3_11 / INTAGLIO_PYTHON3_13 (the Makefile
passes its PY311 / PY313), else the interpreter running the tests if its
version matches, else pyenv's or PATH's python3.X.
"""
from __future__ import annotations

import fcntl
import glob
import os
import shutil
import subprocess
import sys
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def cache_root() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "intaglio" / "envs"


def base_python(minor: str) -> str:
    """An interpreter of Python `minor` (e.g. "3.13") to make a venv from."""
    explicit = os.environ.get(f"INTAGLIO_PYTHON{minor.replace('.', '_')}")
    if explicit:
        return explicit
    if f"{sys.version_info[0]}.{sys.version_info[1]}" == minor:
        return getattr(sys, "_base_executable", sys.executable)
    pyenv = os.environ.get("PYENV_ROOT", str(Path.home() / ".pyenv"))
    found = sorted(glob.glob(f"{pyenv}/versions/{minor}.*/bin/python{minor}"))
    if found:
        return found[-1]
    on_path = shutil.which(f"python{minor}")
    if on_path:
        return on_path
    pytest.fail(f"Python {minor} not found: install it or set INTAGLIO_PYTHON{minor.replace('.', '_')}")


def _run(cmd, **kwargs):
    out = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kwargs)
    if out.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} failed:\n{out.stdout[-2000:]}\n{out.stderr[-4000:]}")
    return out.stdout


NUMPY_REQUIREMENT = ("from importlib.metadata import requires\n"
                     "print(next(r.split(';')[0] for r in requires('bpy') if r.replace(' ', '').startswith('numpy')))")


def clean_env(bpy_version: str, minor: str) -> Path:
    """The cached environment's python: `bpy==bpy_version` without its other
    dependencies, and the numpy its metadata asks for (made on first use, under a
    lock so parallel test runs on one machine share it)."""
    env = cache_root() / f"bpy-{bpy_version}-py{minor}"
    python = env / "bin" / "python"
    env.parent.mkdir(parents=True, exist_ok=True)
    with open(env.parent / f".{env.name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if (env / ".complete").exists() and python.exists():
            return python
        shutil.rmtree(env, ignore_errors=True)
        _run([base_python(minor), "-m", "venv", env])
        wheelhouse = cache_root().parent / "wheelhouse"  # shared with the Makefile's venv rule
        pip = [python, "-m", "pip", "--disable-pip-version-check"]
        _run(pip + ["download", "--quiet", "--no-deps", "-d", wheelhouse, f"bpy=={bpy_version}"], timeout=3600)
        install = pip + ["install", "--quiet", "--no-deps", "--find-links", wheelhouse]
        _run(install + [f"bpy=={bpy_version}"], timeout=1200)
        _run(install + [_run([python, "-c", NUMPY_REQUIREMENT]).strip()], timeout=1200)
        (env / ".complete").write_text(_run([python, "-m", "pip", "freeze"]))
    return python


@pytest.fixture(scope="session")
def zip_path() -> Path:
    import tomllib

    version = tomllib.loads((ROOT / "blender_manifest.toml").read_text())["version"]
    path = ROOT / "dist" / f"intaglio-{version}.zip"
    if not path.exists():
        pytest.fail(f"{path} is missing: run `make dist` (make test does)")
    return path


_PREPARING: dict[tuple[str, str], Future] = {}


@pytest.hookimpl(trylast=True)  # after -m/-k deselection
def pytest_collection_modifyitems(session, config, items):
    """Run the clean-environment tests last, and start making their missing
    environments now, in parallel threads, so the bpy downloads overlap the rest
    of the suite."""
    ours = [item for item in items if item.get_closest_marker("clean_env")]
    if not ours:
        return
    items[:] = [item for item in items if not item.get_closest_marker("clean_env")] + ours
    needed = sorted({(item.callspec.params["bpy_version"], item.callspec.params["python"]) for item in ours
                     if "bpy_version" in getattr(getattr(item, "callspec", None), "params", {})})
    if needed:
        pool = ThreadPoolExecutor(max_workers=len(needed), thread_name_prefix="clean-env")
        for key in needed:
            _PREPARING[key] = pool.submit(clean_env, *key)
        pool.shutdown(wait=False)


@pytest.fixture(scope="session")
def make_clean_env():
    """make_clean_env(bpy_version, python_minor) -> the environment's python
    (waiting for the one being made in the background, if it is)."""
    def get(bpy_version: str, minor: str) -> Path:
        pending = _PREPARING.get((bpy_version, minor))
        return pending.result() if pending is not None else clean_env(bpy_version, minor)

    return get
