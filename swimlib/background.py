"""Work that nothing later reads, run in a forked process on a second core.

:func:`swimlib.pipeline.run` computes stage 1's residual analysis (Winter's curves for notebook 01, about 0.2 s)
here while stages 2-4 go on. A fork copies the process as it is, so the work needs no arguments sent and no imports
repeated. It is used only where it is safe: the 'fork' start method exists, not on macOS (its system libraries are
not fork-safe), with no other Python thread running (a fork copies only the calling thread; a lock another thread
held would stay locked in the child, e.g. in a Jupyter kernel or beside a tqdm bar's monitor thread; native BLAS
thread pools, such as the OpenBLAS of numpy's wheels, handle a fork themselves) and not inside a daemonic process
(which multiprocessing does not let have children, e.g. a dask worker). Elsewhere, or if the fork fails,
:meth:`Tasks.submit` runs the work in line.

A child's error is raised again by :meth:`Task.result` with the child's traceback as its cause; Ctrl-C (which the
child ignores) or an error in the parent ends the child (:func:`tasks`).
"""
from __future__ import annotations

import contextlib
import multiprocessing
import signal
import sys
import threading
import traceback


def fork_is_safe() -> bool:
    """Whether a fork now is safe (see the module docstring)."""
    return (sys.platform != "darwin" and "fork" in multiprocessing.get_all_start_methods()
            and threading.active_count() == 1 and not multiprocessing.current_process().daemon)


class ChildTraceback(Exception):
    """The traceback of an error in a background process (the ``__cause__`` of the error raised again)."""


class Task:
    """One call running in a forked child, or already done in line."""

    def __init__(self, process=None, receive=None, value=None):
        self._process, self._receive, self._value, self._error = process, receive, value, None
        self.forked = process is not None             # whether it runs (ran) in a child

    def result(self):
        """Wait for the call; return its value or raise its error (again on every call)."""
        if self._error is not None:
            raise self._error
        if self._process is None:
            return self._value
        try:
            outcome = self._receive.recv()
        except EOFError:                               # it died without a word (killed, out of memory)
            self._finish()
            self._error = RuntimeError(f"a background process ended without a result (exit code "
                                       f"{self._exitcode})")
            raise self._error from None
        except Exception as error:                     # sent, but cannot be rebuilt here (e.g. an odd exception)
            self.stop()
            self._error = RuntimeError(f"the result of a background process could not be read back ({error!r})")
            raise self._error from error
        except BaseException:                          # Ctrl-C while waiting
            self.stop()
            raise
        self._finish()
        status, value, child_traceback = outcome
        if status == "error":
            value.__cause__ = ChildTraceback(child_traceback)
            self._error = value
            raise value
        self._value = value
        return value

    def stop(self) -> None:
        """End the child if it still runs (after an error or Ctrl-C in the parent)."""
        if self._process is not None and self._process.is_alive():
            self._process.terminate()
        self._finish()

    def _finish(self) -> None:
        if self._process is None:
            return
        self._process.join()
        self._exitcode = self._process.exitcode
        self._process.close()
        self._receive.close()
        self._process = None


def _child(send, fn, args) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)       # Ctrl-C reaches the whole group: the parent stops the child
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    try:
        outcome = ("ok", fn(*args), None)
    except BaseException as error:                      # noqa: BLE001 - every error goes back to the parent
        outcome = ("error", error, traceback.format_exc())
    try:
        send.send(outcome)
    except Exception as error:                          # an unpicklable value or error: say what it was
        send.send(("error", RuntimeError(f"background {getattr(fn, '__name__', fn)}: {outcome[1]!r} could not be "
                                         f"sent back ({error})"), outcome[2]))
    send.close()


class Tasks:
    """Calls submitted in one :func:`tasks` block."""

    def __init__(self):
        self._running: list[Task] = []

    def submit(self, fn, *args) -> Task:
        """Start ``fn(*args)`` in a forked child if :func:`fork_is_safe`, else call it now (its error is raised
        here then, as in line)."""
        if not fork_is_safe():
            return Task(value=fn(*args))
        context = multiprocessing.get_context("fork")
        receive, send = context.Pipe(duplex=False)
        process = context.Process(target=_child, args=(send, fn, args), daemon=True)
        task = Task(process, receive)
        blocked = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})   # Ctrl-C waits until it is tracked
        try:
            process.start()
            self._running.append(task)
        except OSError:                                 # no fork possible now (no memory, process limit)
            receive.close()
            task = None
        finally:
            send.close()
            signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
        return task if task is not None else Task(value=fn(*args))


@contextlib.contextmanager
def tasks():
    """Yield a :class:`Tasks`; leaving the block waits for every call (its errors are left to
    :meth:`Task.result`), or, on an error or Ctrl-C, ends them."""
    pool = Tasks()
    try:
        yield pool
    except BaseException:
        for task in pool._running:
            task.stop()
        raise
    try:
        for task in pool._running:
            with contextlib.suppress(Exception):
                task.result()
    except BaseException:                               # Ctrl-C while waiting: end the others too
        for task in pool._running:
            task.stop()
        raise
