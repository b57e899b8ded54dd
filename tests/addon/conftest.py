"""Add-on tests: the PyPI bpy module with the add-on enabled from this
checkout, through a local extension repository whose only entry is a
symlink to the checkout. Blender's user folder is a fresh temporary one, so
nothing of the developer's own Blender set-up is read or changed."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
_USER = tempfile.mkdtemp(prefix="intaglio-blender-user-")
os.environ["BLENDER_USER_RESOURCES"] = _USER  # before bpy is imported

bpy = pytest.importorskip("bpy")

REPO_MODULE = "intaglio_dev"
ADDON_MODULE = f"bl_ext.{REPO_MODULE}.intaglio"


def _enable_from_checkout() -> None:
    repo_dir = Path(_USER) / "dev_repo"
    repo_dir.mkdir(parents=True, exist_ok=True)
    link = repo_dir / "intaglio"
    if not link.exists():
        link.symlink_to(ROOT, target_is_directory=True)
    repos = bpy.context.preferences.extensions.repos
    if not any(r.module == REPO_MODULE for r in repos):
        repos.new(name=REPO_MODULE, module=REPO_MODULE, custom_directory=str(repo_dir), source="USER")
    result = bpy.ops.preferences.addon_enable(module=ADDON_MODULE)
    assert result == {"FINISHED"}, f"could not enable {ADDON_MODULE}"


@pytest.fixture(scope="session")
def addon():
    """The enabled add-on's package (bl_ext.intaglio_dev.intaglio)."""
    import importlib

    _enable_from_checkout()
    return importlib.import_module(ADDON_MODULE)


@pytest.fixture
def scene(addon):
    """An empty scene for each test (the add-on stays enabled)."""
    bpy.ops.wm.read_homefile(use_empty=True)
    return bpy.context.scene


def _run_operator(op, **kwargs):
    """Call bpy.ops.intaglio.<op>(**kwargs) in EXEC mode; returns the result set.

    Operators report errors through self.report; in the bpy module an ERROR
    report surfaces as RuntimeError, which we return as ({'ERROR'}, message).
    """
    fn = getattr(bpy.ops.intaglio, op)
    try:
        return fn("EXEC_DEFAULT", **kwargs), ""
    except RuntimeError as exc:
        return {"ERROR"}, str(exc)


@pytest.fixture
def run_op(addon):
    """run_op("compute") -> (result set, error message or "")."""
    return _run_operator
