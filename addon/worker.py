"""A render on a Python thread: the core releases the GIL, bpy stays on the main thread.

The worker only touches amrstitch and a queue; the main thread calls `poll()` (from a
modal timer) to take the passes that are done, and shows them.
"""

import queue
import threading

from . import dataset, render_job


class RenderWorker:
    def __init__(self, snap: render_job.RenderSnapshot) -> None:
        import amrstitch

        self.snap = snap
        self.control = amrstitch.RenderControl()
        self.num_passes = max(1, len(snap.level_opacity))
        self.passes_done = 0
        self.error: str | None = None
        self.finished = False
        self._progress = 0.0
        self._queue: queue.Queue = queue.Queue()
        self._thread = threading.Thread(target=self._run, name="amr-render", daemon=True)

    def start(self) -> "RenderWorker":
        self._thread.start()
        return self

    def _run(self) -> None:
        try:
            # One pass per level of this step (a series' steps may differ).
            snap = self.snap
            h = dataset.hierarchy(snap.path, snap.field, snap.max_level, snap.dtype)
            self.num_passes = h.num_levels
            for rendered in render_job.passes(self.snap, self.control):
                if self.control.cancelled:
                    break  # a pass that ended after cancel may be incomplete
                self._queue.put(("pass", rendered))
            self._queue.put(("done", None))
        except Exception as exc:  # reported on the main thread
            self._queue.put(("error", f"{exc}"))

    def cancel(self) -> None:
        self.control.cancel()

    @property
    def progress(self) -> float:
        """Overall fraction done (never decreasing): passes shown plus the running one's
        share; the core's per-pass progress restarts at 0 with each pass."""
        if self.finished and self.error is None and not self.control.cancelled:
            return 1.0
        done = min(self.passes_done + float(self.control.progress), self.num_passes)
        self._progress = max(self._progress, done / self.num_passes)
        return self._progress

    def wait(self) -> None:
        """Block until the worker has stopped (after cancel: the current tile)."""
        self._thread.join()
        self.poll()

    def poll(self) -> list:
        """The passes finished since the last call (never blocks); sets `finished`."""
        ready = []
        while True:
            try:
                kind, payload = self._queue.get_nowait()
            except queue.Empty:
                return ready
            if kind == "pass":
                self.passes_done += 1
                ready.append(payload)
            else:
                if kind == "error":
                    self.error = payload
                self.finished = True
                self._thread.join()
                return ready
