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

The demo job runs once per environment, in a subprocess started as soon as the
suite is collected (one at a time, each once its environment is ready), so the
three runs overlap the rest of the suite on the other core; the tests then check
what each run printed and wrote (`demo_in_clean_env`). Their folders are removed
at the end of the session.
"""
from __future__ import annotations

import fcntl
import glob
import os
import shutil
import subprocess
import sys
import tempfile
import threading
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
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


def _zip_path() -> Path:
    import tomllib

    version = tomllib.loads((ROOT / "blender_manifest.toml").read_text())["version"]
    return ROOT / "dist" / f"intaglio-{version}.zip"


@pytest.fixture(scope="session")
def zip_path() -> Path:
    path = _zip_path()
    if not path.exists():
        pytest.fail(f"{path} is missing: run `make dist` (make test does)")
    return path


# The Exact simulation covers the lettering's operations only: manifold3d's hull
# and boolean per move (~0.1 s) would take hours on the relief finishes' ~100,000
# moves; these three (~2,200 moves) take about a minute. Fast covers the whole job.
EXACT_KINDS = "POCKET,PROFILE,VCARVE"
DEMO_TIMEOUT = 1800  # seconds for one demo run


@dataclass
class DemoRun:
    """One run of examples/demo.py in a clean environment."""

    python: Path  # the environment's interpreter
    home: Path  # HOME and TMPDIR of the run
    out: Path  # demo.blend, demo.ngc, demo.png
    stock: Path  # stock-fast.npz, stock-exact.npz
    exact_kinds: str  # the operation kinds the Exact simulation covered
    returncode: int
    stdout: str
    stderr: str


_PREPARING: dict[tuple[str, str], Future] = {}
_DEMOS: dict[tuple[str, str], Future] = {}
_RUNNING: set[subprocess.Popen] = set()
_LOCK = threading.Lock()
_DEMO_ROOT: list[Path] = []
_STOPPING = threading.Event()  # the session is over: start no more demo runs


def run_demo(key: tuple[str, str], root: Path) -> DemoRun:
    """The demo job in the environment `key` (made or being made), as a user runs it:
    the zip installed into a fresh Blender user folder, both simulation methods."""
    python = _PREPARING[key].result()
    home = root / f"bpy-{key[0]}-py{key[1]}"
    out, stock = home / "out", home / "stock"
    home.mkdir(parents=True)
    cmd = [str(python), str(ROOT / "examples" / "demo.py"), "--zip", str(_zip_path()), "--out", str(out),
           "--simulate", "fast,exact", "--exact-kinds", EXACT_KINDS, "--stock-out", str(stock)]
    env = {"PATH": "/usr/bin:/bin", "HOME": str(home), "TMPDIR": str(home)}
    with _LOCK:
        if _STOPPING.is_set():
            raise RuntimeError("the test session ended before this demo run started")
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        _RUNNING.add(proc)
    try:
        stdout, stderr = proc.communicate(timeout=DEMO_TIMEOUT)
    except subprocess.TimeoutExpired:
        proc.kill()
        stdout, stderr = proc.communicate()
        stderr += f"\n(the demo was stopped after {DEMO_TIMEOUT} s)"
    finally:
        with _LOCK:
            _RUNNING.discard(proc)
    return DemoRun(python, home, out, stock, EXACT_KINDS, proc.returncode, stdout, stderr)


@pytest.hookimpl(trylast=True)  # after -m/-k deselection
def pytest_collection_modifyitems(session, config, items):
    """Run the clean-environment tests last; start making their missing environments
    now, in parallel threads, so the bpy downloads overlap the rest of the suite, and
    the demo in each environment (one at a time) as soon as it is ready."""
    ours = [item for item in items if item.get_closest_marker("clean_env")]
    if not ours:
        return
    items[:] = [item for item in items if not item.get_closest_marker("clean_env")] + ours
    # in the order the tests ask for them, so the first test's demo is the first to finish
    needed = list(dict.fromkeys((item.callspec.params["bpy_version"], item.callspec.params["python"])
                                for item in ours
                                if "bpy_version" in getattr(getattr(item, "callspec", None), "params", {})))
    if not needed:
        return
    envs = ThreadPoolExecutor(max_workers=len(needed), thread_name_prefix="clean-env")
    for key in needed:
        _PREPARING[key] = envs.submit(clean_env, *key)
    envs.shutdown(wait=False)
    if _zip_path().exists():  # else the tests fail, naming `make dist`
        _DEMO_ROOT.append(Path(tempfile.mkdtemp(prefix="intaglio-clean-env-demos-")))
        demos = ThreadPoolExecutor(max_workers=1, thread_name_prefix="clean-env-demo")
        for key in needed:
            _DEMOS[key] = demos.submit(run_demo, key, _DEMO_ROOT[0])
        demos.shutdown(wait=False)


def pytest_sessionfinish(session, exitstatus):
    """Stop demo runs still going (an interrupted or failed session) and remove their folders."""
    for future in _DEMOS.values():
        future.cancel()
    with _LOCK:
        _STOPPING.set()
        for proc in _RUNNING:
            proc.kill()
    for root in _DEMO_ROOT:
        shutil.rmtree(root, ignore_errors=True)


@pytest.fixture(scope="session")
def make_clean_env():
    """make_clean_env(bpy_version, python_minor) -> the environment's python
    (waiting for the one being made in the background, if it is)."""
    def get(bpy_version: str, minor: str) -> Path:
        pending = _PREPARING.get((bpy_version, minor))
        return pending.result() if pending is not None else clean_env(bpy_version, minor)

    return get


@pytest.fixture(scope="session")
def demo_in_clean_env(zip_path):
    """demo_in_clean_env(bpy_version, python_minor) -> its DemoRun (waiting for it)."""
    def get(bpy_version: str, minor: str) -> DemoRun:
        pending = _DEMOS.get((bpy_version, minor))
        if pending is None:
            pytest.fail(f"no demo run was started for bpy {bpy_version} / Python {minor}")
        return pending.result()

    return get
