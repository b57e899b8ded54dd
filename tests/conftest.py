"""Shared test set-up.

- The checkout is importable as the package `intaglio` (a symlink under
  build/), so `from intaglio.cam import ...` works without bpy.
- The engine comes from build/pyengine (where `make test` installs the wheel)
  unless an intaglio_native is importable already (e.g. a developer's
  PYTHONPATH pointing at a CMake build tree).
"""
from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BUILD = ROOT / "build"


def _package_root() -> Path:
    pkg_root = BUILD / "pkgroot"
    link = pkg_root / "intaglio"
    pkg_root.mkdir(parents=True, exist_ok=True)
    if not link.exists():
        try:
            link.symlink_to(ROOT, target_is_directory=True)
        except FileExistsError:
            pass
    return pkg_root


sys.path.insert(0, str(_package_root()))
if importlib.util.find_spec("intaglio_native") is None and (BUILD / "pyengine").is_dir():
    sys.path.insert(0, str(BUILD / "pyengine"))
os.environ.setdefault("INTAGLIO_TEST_ROOT", str(ROOT))
