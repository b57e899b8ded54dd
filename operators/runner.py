"""Running prepared operations: synchronously (execute, batch scripts, tests)
or on a worker thread with a modal timer (invoke), progress in the status bar
and Esc to cancel. Only the main thread touches bpy; the worker only calls
cam/ and the engine with arrays gathered beforehand."""
from __future__ import annotations

import threading
import traceback

from ..cam import operations


class CancelFlag:
    """Passed to cam/ and the engine; wraps the engine's CancelToken when available."""

    def __init__(self):
        try:
            import intaglio_native
            self.token = intaglio_native.CancelToken()
        except ImportError:
            self.token = None
        self._flag = False

    def cancel(self):
        self._flag = True
        if self.token is not None:
            self.token.cancel()

    @property
    def cancelled(self) -> bool:
        return self._flag


class Cancelled(Exception):
    pass


def compute_all(prepared, progress=None, cancel: CancelFlag | None = None):
    """Compute each prepared operation in turn; returns [(prepared, its toolpaths)]."""
    results = []
    fresh = {}  # toolpaths computed in this run, by toolpath name (a V-carve's floor by its own)
    n = len(prepared)
    for i, p in enumerate(prepared):
        if cancel is not None and cancel.cancelled:
            raise Cancelled()
        p.inputs.previous_toolpaths = previous_of(p, fresh)

        def sub_progress(fraction, i=i):
            if progress is not None:
                progress((i + min(max(fraction, 0.0), 1.0)) / n)
            return not (cancel is not None and cancel.cancelled)

        toolpaths = operations.compute(p.kind, p.inputs, p.tool, p.params, sub_progress,
                                       cancel.token if cancel is not None else None, name=p.name)
        for tp in toolpaths:
            tp.safe_z = p.safe_z
            fresh[tp.name] = tp
        results.append((p, toolpaths))
    if progress is not None:
        progress(1.0)
    return results


_STARTED: list = []  # BackgroundRuns started, until their threads end (busy())


def busy() -> str | None:
    """What a background run (Compute, Compute All, Simulate) still working is doing ("computing"),
    or None. The operators that start one refuse in poll() meanwhile: one at a time."""
    _STARTED[:] = [run for run in _STARTED if not run.done]
    return _STARTED[0].label if _STARTED else None


class BackgroundRun:
    """work(progress, cancel) on a worker thread; the modal operator polls it.

    `work` must not touch bpy: it gets plain data gathered beforehand.
    """

    def __init__(self, work, label: str = "computing"):
        self.work = work
        self.label = label  # what it does, for the status bar and poll messages
        self.cancel = CancelFlag()
        self.fraction = 0.0
        self.results = None
        self.error: BaseException | None = None
        self.trace = ""
        self._thread = threading.Thread(target=self._run, name="intaglio-compute", daemon=True)

    def start(self):
        self._thread.start()
        _STARTED.append(self)

    def _progress(self, fraction):
        self.fraction = fraction

    def _run(self):
        try:
            self.results = self.work(self._progress, self.cancel)
        except BaseException as exc:  # reported on the main thread
            self.error = exc
            self.trace = traceback.format_exc()

    @property
    def done(self) -> bool:
        return not self._thread.is_alive()

    def join(self, timeout=None):
        self._thread.join(timeout)


def previous_of(p, fresh: dict) -> list:
    """The toolpaths of the operations above p, in order: computed in this run, else from the scene."""
    out = []
    for name in getattr(p, "previous", []):
        tp = fresh.get(name) or p.scene_previous.get(name)
        if tp is None:
            raise ValueError(f"operation '{p.name}' starts from the stock the operations above it leave, "
                             f"but '{name}' has no toolpath yet: compute it first (or use Compute All)")
        out.append(tp)
    return out
