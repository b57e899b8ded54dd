"""Shared test set-up.

- The checkout is importable as the package `intaglio` (a symlink under
  build/), so `from intaglio.cam import ...` works without bpy.
- The engine comes from build/pyengine (where `make test` installs the wheel)
  unless an intaglio_native is importable already (e.g. a developer's
  PYTHONPATH pointing at a CMake build tree).
- Hypothesis runs derandomized (the "ci" profile): every run of the suite,
  on every clone, draws the same examples, so `make test` is not a lottery.
  `make explore` (INTAGLIO_HYPOTHESIS=explore) draws new random examples for
  development; a failure it finds becomes an explicit `@example` or fixture.
"""
from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path

from hypothesis import settings

settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
settings.register_profile("explore", derandomize=False, print_blob=True)
settings.load_profile(os.environ.get("INTAGLIO_HYPOTHESIS", "ci"))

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
