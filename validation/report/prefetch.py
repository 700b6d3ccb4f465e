"""The report's sweeps, started early: with ``--jobs N`` (N >= 2, local processes) the report hands
its sweeps (the stability map, Figs. 5, 12-14) to one background process as soon as the backends
are built; that process runs them through :func:`flexchaos.analysis.run_sweep` with N workers while
the report's own process goes on with the main runs, which are serial. The N workers are one pool
for all the sweeps (:class:`flexchaos.analysis.shared_pool`): each worker imports the engines and
builds a backend once, not once per sweep. The sweeps are resumable
folders, so the report later runs exactly the same ``run_sweep`` calls as without the prefetch
and reads the points from disk: results, files and failed points are the same either way; only
the order in which they were computed differs.

The report waits for an item (:meth:`Prefetch.wait`) before it runs that sweep itself, so the
two never compute the same folder at once. A prefetch that fails or dies leaves the rest to the
report's own call, which computes what is missing and raises what is wrong; :meth:`stop` ends
the background process and its workers (an interrupted report leaves nothing running)."""

from __future__ import annotations

import multiprocessing as mp
import os
import signal


def _run_items(items, jobs, done):
    """In the background process: each (fn, args, kwargs) in order, then its index into ``done``.
    An exception is not raised here (the report's own call of the same item will): its index and
    message go into ``done`` and the next item runs."""
    os.setpgrp()             # its own process group: stop() ends it with its workers
    parent = os.getppid()

    def orphaned():          # the report was killed outright (SIGKILL): end the group too
        import time
        while True:
            time.sleep(1.0)
            if os.getppid() != parent:
                os.killpg(0, signal.SIGKILL)
    import threading
    threading.Thread(target=orphaned, daemon=True).start()
    from ...analysis.sweep import shared_pool
    with shared_pool(jobs):  # one pool of workers for all items: their start-up is paid once
        for k, (fn, args, kwargs) in enumerate(items):
            try:
                fn(*args, **kwargs)
                done.put((k, None))
            except BaseException as exc:   # noqa: BLE001 (reported to the parent, which repeats the item)
                done.put((k, f"{type(exc).__name__}: {exc}"))
                if isinstance(exc, KeyboardInterrupt):
                    return


class Prefetch:
    """Run ``items`` = [(fn, args, kwargs), ...] (picklable top-level functions) in a background
    process with ``jobs`` sweep workers, in order."""

    def __init__(self, items, jobs: int):
        self.items = list(items)
        self.finished: dict[int, str | None] = {}
        ctx = mp.get_context("spawn")
        self._done = ctx.Queue()
        self._proc = ctx.Process(target=_run_items, args=(self.items, int(jobs), self._done), daemon=False,
                                 name="flexchaos-prefetch")
        self._proc.start()

    def wait(self, k: int) -> str | None:
        """Block until item ``k`` is done (or the process is gone): None, or the message of what
        went wrong there (the report's own call then computes or raises it)."""
        import queue
        while k not in self.finished:
            try:
                i, err = self._done.get(timeout=1.0)
                self.finished[i] = err
            except queue.Empty:
                if not self._proc.is_alive():
                    try:       # the last messages may still be in the pipe
                        while True:
                            i, err = self._done.get_nowait()
                            self.finished[i] = err
                    except queue.Empty:
                        pass
                    if k not in self.finished:
                        self.finished[k] = f"the prefetch process ended (exit code {self._proc.exitcode})"
        return self.finished[k]

    def stop(self):
        """End the background process and its sweep workers (its own process group)."""
        for sig, fallback in ((signal.SIGTERM, self._proc.terminate), (signal.SIGKILL, self._proc.kill)):
            if not self._proc.is_alive():
                break
            try:
                os.killpg(self._proc.pid, sig)
            except (ProcessLookupError, PermissionError):
                fallback()
            self._proc.join(timeout=10)
        self._done.close()
