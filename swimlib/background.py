"""Work that nothing later reads, run in a forked process on a second core.

:func:`swimlib.pipeline.run` computes stage 1's residual analysis (Winter's curves for notebook 02, about 0.2 s)
here while stages 2-4 go on. A fork copies the process as it is, so the work needs no arguments sent and no imports
repeated. It is used only where it is safe: the 'fork' start method exists, not on macOS (its system libraries are
not fork-safe), with no other thread running (a fork copies only the calling thread; a lock another thread held
would stay locked in the child, e.g. in a Jupyter kernel) and not inside a daemonic process (which multiprocessing
does not let have children, e.g. a dask worker). Elsewhere :meth:`Tasks.submit` runs the work in line.
"""
from __future__ import annotations

import contextlib
import multiprocessing
import signal
import sys
import threading


def fork_is_safe() -> bool:
    """Whether a fork now is safe (see the module docstring)."""
    return (sys.platform != "darwin" and "fork" in multiprocessing.get_all_start_methods()
            and threading.active_count() == 1 and not multiprocessing.current_process().daemon)


class Task:
    """One call running in a forked child (or already done in line)."""

    def __init__(self, process=None, receive=None, value=None, error=None):
        self._process, self._receive, self._value, self._error = process, receive, value, error
        self.forked = process is not None             # whether it runs (ran) in a child

    def result(self):
        """Wait for the call; return its value or raise its error."""
        if self._error is not None:
            raise self._error
        if self._process is None:
            return self._value
        process, self._process = self._process, None
        try:
            status, value = self._receive.recv()
        except EOFError:                               # it died without a word (killed, out of memory)
            status, value = "lost", None
        finally:
            self._receive.close()
            process.join()
        if status == "lost":
            raise RuntimeError(f"a background process ended without a result (exit code {process.exitcode})")
        if status == "error":
            self._error = value
            raise value
        self._value = value
        return value

    def stop(self) -> None:
        """End the child if it still runs (after an error or Ctrl-C in the parent)."""
        if self._process is not None:
            self._process.terminate()
            self._process.join()
            self._receive.close()
            self._process = None


def _child(send, fn, args) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)       # Ctrl-C reaches the whole group: the parent stops the child
    try:
        outcome = ("ok", fn(*args))
    except BaseException as error:                      # noqa: BLE001 - every error goes back to the parent
        outcome = ("error", error)
    try:
        send.send(outcome)
    except Exception as error:                          # an unpicklable value or error: say what it was
        send.send(("error", RuntimeError(f"background {getattr(fn, '__name__', fn)}: {outcome[1]!r} "
                                         f"({error})")))
    send.close()


class Tasks:
    """Calls submitted in one :func:`tasks` block."""

    def __init__(self):
        self._running: list[Task] = []

    def submit(self, fn, *args) -> Task:
        """Start ``fn(*args)`` in a forked child if :func:`fork_is_safe`, else call it now; either way its error is
        raised by :meth:`Task.result`."""
        if not fork_is_safe():
            try:
                return Task(value=fn(*args))
            except Exception as error:                  # noqa: BLE001 - raised by result(), as from a child
                return Task(error=error)
        context = multiprocessing.get_context("fork")
        receive, send = context.Pipe(duplex=False)
        process = context.Process(target=_child, args=(send, fn, args), daemon=True)
        process.start()
        send.close()
        task = Task(process, receive)
        self._running.append(task)
        return task


@contextlib.contextmanager
def tasks():
    """Yield a :class:`Tasks`; leaving the block waits for every call, or, on an error, stops them."""
    pool = Tasks()
    try:
        yield pool
    except BaseException:
        for task in pool._running:
            task.stop()
        raise
    for task in pool._running:
        with contextlib.suppress(Exception):            # the caller reads each result; here only the waiting
            task.result()
