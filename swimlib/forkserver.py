"""Report kernels forked from one process that has already imported what every notebook imports (POSIX only).

A report runs six notebooks, each in its own IPython kernel. Started from scratch, each kernel spends about 1.5 s of
CPU importing the same modules (IPython and ipykernel, numpy, scipy, pandas, matplotlib, swimlib) before its first
cell computes anything: on a 2-core machine a sixth of the whole report. :class:`ForkServer` starts one Python
process that imports them once (:data:`PRELOAD`) and then forks a fresh kernel process for each notebook on request.
Each kernel is still its own process with its own memory, environment, working folder and connection file, started
exactly as ``python -m ipykernel_launcher -f CONNECTION_FILE`` would be (own session and process group, standard
input from ``/dev/null``, output to the server's standard error); it only skips the imports. Nothing is imported in
the server that would start a thread, open a socket or draw (matplotlib's backend is loaded by the kernel's first
figure, so the inline backend hooks into the kernel's IPython as usual); what decides at import whether it runs in a
kernel is imported as in one (:data:`AS_IN_A_KERNEL`). `tests/test_report.py` compares a forked and a started kernel
output for output.

:class:`ForkProvisioner` is the jupyter_client kernel provisioner that asks the server for the kernel instead of
starting a process; with no server, another kernel command or a server that died, it starts the kernel the normal way.
``SWIMLIB_REPORT_FORK=0`` turns the server off.

Protocol (one JSON object per line): the server says ``{"ready": [names imported]}``; each request
``{"argv": [...], "env": {...}, "cwd": "..."}`` is answered ``{"pid": N}`` once the child runs in its own session.
The server exits when its standard input closes; its kernels exit when it does (ipykernel's parent poller, pointed at
the server).
"""
from __future__ import annotations

import contextlib
import json
import logging
import os
import signal
import subprocess
import sys
import threading
import time
from functools import lru_cache

log = logging.getLogger(__name__)

#: what every report notebook imports, and what the stages they call import on first use
PRELOAD = ("numpy", "scipy.linalg", "scipy.interpolate", "scipy.optimize", "scipy.special",
           "scipy.spatial.transform", "pandas", "matplotlib", "matplotlib.pyplot", "IPython", "IPython.display",
           "ipykernel.kernelapp", "ipykernel.ipkernel", "swimlib.pipeline", "swimlib.analysis", "swimlib.plots",
           "swimlib.markers", "swimlib.io", "swimlib.swum", "swimlib.simulation", "swimlib.uncertainty",
           "swimlib.animation")

#: modules that decide at import whether they run in a Jupyter kernel (pandas: ``display.max_columns`` 20 in a
#: kernel, 0 = "the terminal's width" elsewhere, which cuts wide tables): imported as in a kernel (`_as_in_a_kernel`)
AS_IN_A_KERNEL = ("pandas",)
#: modules that decide it at import and are not preloaded: the server must not have imported them
INTERACTIVE_AT_IMPORT = ("tqdm.auto",)


def available() -> bool:
    """Forking kernels is possible here (POSIX fork) and not turned off (``SWIMLIB_REPORT_FORK=0``)."""
    return hasattr(os, "fork") and os.environ.get("SWIMLIB_REPORT_FORK", "1") != "0"


class ForkServer:
    """The client side: starts the server process with environment ``env`` and asks it for kernels.

    Thread-safe (the report starts notebooks from several threads). :meth:`spawn` raises ``OSError`` when the
    server is gone; :meth:`close` ends it (the kernels it forked end with it)."""

    def __init__(self, env: dict | None = None, preload=PRELOAD):
        self._lock = threading.Lock()
        self._process = subprocess.Popen([sys.executable, "-m", "swimlib.forkserver", *preload], env=env,
                                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, bufsize=1)
        self._ready = None

    def _wait_ready(self) -> None:
        if self._ready is None:
            line = self._process.stdout.readline()
            if not line:
                raise OSError(f"the kernel fork server exited before it was ready (code {self._process.poll()})")
            self._ready = json.loads(line)["ready"]

    @property
    def alive(self) -> bool:
        return self._process.poll() is None

    def spawn(self, argv, env: dict, cwd) -> int:
        """Fork a kernel: ``argv`` as ``sys.argv`` (e.g. ``["ipykernel_launcher", "-f", FILE]``), ``env`` as its
        whole environment, ``cwd`` its working folder. Returns its pid."""
        with self._lock:
            self._wait_ready()
            try:
                self._process.stdin.write(json.dumps({"argv": list(argv), "env": dict(env),
                                                      "cwd": str(cwd or os.getcwd())}) + "\n")
                self._process.stdin.flush()
                line = self._process.stdout.readline()
            except (BrokenPipeError, ValueError) as exc:
                raise OSError(f"the kernel fork server is gone: {exc}") from exc
            if not line:
                raise OSError(f"the kernel fork server is gone (exit code {self._process.poll()})")
            return int(json.loads(line)["pid"])

    def close(self) -> None:
        with self._lock:
            if self._process.stdin and not self._process.stdin.closed:
                self._process.stdin.close()
            try:
                self._process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self._process.kill()
                self._process.wait()
            self._process.stdout.close()


class ForkedProcess:
    """The part of :class:`subprocess.Popen` that jupyter_client's provisioner uses, for a kernel forked by the
    server (a sibling, not a child of this process: the server reaps it, so it is gone once it has exited)."""

    stdin = stdout = stderr = None

    def __init__(self, pid: int):
        self.pid = pid
        self.returncode = None

    def poll(self):
        if self.returncode is None:
            try:
                os.kill(self.pid, 0)
            except ProcessLookupError:
                self.returncode = 0           # the exit status belongs to the server, which reaped it
            except PermissionError:           # pragma: no cover - the pid was reused by another user's process
                self.returncode = 0
        return self.returncode

    def wait(self, timeout=None):
        deadline = None if timeout is None else time.monotonic() + timeout
        while self.poll() is None:
            if deadline is not None and time.monotonic() > deadline:
                raise subprocess.TimeoutExpired(f"kernel {self.pid}", timeout)
            time.sleep(0.02)
        return self.returncode

    def send_signal(self, signum: int) -> None:
        if self.poll() is None:
            os.kill(self.pid, signum)

    def kill(self) -> None:
        self.send_signal(signal.SIGKILL)

    def terminate(self) -> None:
        self.send_signal(signal.SIGTERM)


@lru_cache(maxsize=1)
def _provisioner_class():
    from jupyter_client.provisioning import LocalProvisioner

    class ForkProvisioner(LocalProvisioner):
        """LocalProvisioner whose kernels come from :attr:`server` when the command is this interpreter's
        ``-m ipykernel_launcher``; otherwise (or if the server fails) started as LocalProvisioner does."""

        server = None

        async def launch_kernel(self, cmd, **kwargs):
            server = self.server
            if server is None or not server.alive or not _is_our_ipykernel(cmd):
                return await super().launch_kernel(cmd, **kwargs)
            env = dict(kwargs.get("env") or os.environ)
            try:
                pid = server.spawn(["ipykernel_launcher", *cmd[3:]], env, kwargs.get("cwd"))
            except OSError as exc:
                log.warning("kernel fork server failed (%s); starting the kernel the normal way", exc)
                return await super().launch_kernel(cmd, **kwargs)
            log.debug("kernel %d forked from the fork server", pid)
            self.process = ForkedProcess(pid)
            self.pid, self.pgid = pid, os.getpgid(pid)
            self.cwd = kwargs.get("cwd") or os.getcwd()
            return self.connection_info

    return ForkProvisioner


def _is_our_ipykernel(cmd) -> bool:
    return (len(cmd) >= 3 and list(cmd[1:3]) == ["-m", "ipykernel_launcher"]
            and os.path.realpath(cmd[0]) == os.path.realpath(sys.executable))


def provisioner(server: ForkServer, kernel_id: str, kernel_spec, parent):
    """A :class:`ForkProvisioner` for one kernel of ``parent`` (a KernelManager)."""
    instance = _provisioner_class()(kernel_id=kernel_id, kernel_spec=kernel_spec, parent=parent)
    instance.server = server
    return instance


# ------------------------------------------------------------------------------------------------ the server
def _fork(request: dict) -> int:
    ready_r, ready_w = os.pipe()
    pid = os.fork()
    if pid:
        os.close(ready_w)
        os.read(ready_r, 1)                   # the child runs in its own session: its pgid is its pid
        os.close(ready_r)
        return pid
    code = 1
    try:
        signal.signal(signal.SIGCHLD, signal.SIG_DFL)   # the kernel waits for its own subprocesses
        signal.signal(signal.SIGINT, signal.default_int_handler)    # as in any Python process: interrupts work
        os.setsid()
        os.close(ready_r)
        os.write(ready_w, b"1")
        os.close(ready_w)
        null = os.open(os.devnull, os.O_RDONLY)
        os.dup2(null, 0)                      # not the server's request pipe
        os.close(null)
        os.dup2(2, 1)                         # the kernel's own output goes where the server's errors go
        os.environ.clear()
        os.environ.update(request["env"], JPY_PARENT_PID=str(os.getppid()))
        os.chdir(request["cwd"])
        # ipykernel read JPY_PARENT_PID when the server imported it: say it again, so that the kernel polls its
        # parent (this server) and ends with it, and does not print the terminal-kernel notice
        sys.argv = [*request["argv"], f"--IPKernelApp.parent_handle={os.getppid()}"]
        if sys.argv[0] == "ipykernel_launcher":   # what `python -m ipykernel_launcher` puts there: the file
            import importlib.util

            sys.argv[0] = importlib.util.find_spec("ipykernel_launcher").origin
        if sys.path and sys.path[0] == "":    # as ipykernel_launcher does
            del sys.path[0]
        from ipykernel import kernelapp

        kernelapp.launch_new_instance()
        code = 0
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except BaseException:                     # noqa: BLE001 - reported, then the child ends
        import traceback

        traceback.print_exc()
    finally:
        os._exit(code)


@contextlib.contextmanager
def _as_in_a_kernel():
    """While importing: ``get_ipython()`` in the builtins returns a shell with a kernel, the check pandas makes."""
    import builtins

    class _Shell:
        kernel = True

    had = hasattr(builtins, "get_ipython")
    previous = getattr(builtins, "get_ipython", None)
    builtins.get_ipython = lambda: _Shell()
    try:
        yield
    finally:
        if had:
            builtins.get_ipython = previous
        else:
            del builtins.get_ipython


def serve(preload) -> None:
    """The server's main loop (``python -m swimlib.forkserver MODULE ...``)."""
    import importlib

    imported, as_in_a_kernel = [], set()
    for name in preload:
        try:
            if name in AS_IN_A_KERNEL and name not in sys.modules:
                with _as_in_a_kernel():
                    importlib.import_module(name)
                as_in_a_kernel.add(name)
            else:
                importlib.import_module(name)
            imported.append(name)
        except Exception as exc:              # noqa: BLE001 - a kernel imports it itself then
            print(f"swimlib.forkserver: not preloaded: {name} ({type(exc).__name__}: {exc})", file=sys.stderr)
    # a kernel would behave differently: do not fork (the report then starts its kernels the normal way)
    wrong = [name for name in INTERACTIVE_AT_IMPORT if name in sys.modules]
    wrong += [name for name in AS_IN_A_KERNEL if name in sys.modules and name not in as_in_a_kernel]
    if wrong:
        raise SystemExit(f"swimlib.forkserver: {wrong} imported while preloading, not as in a kernel; not forking")
    signal.signal(signal.SIGCHLD, signal.SIG_IGN)       # exited kernels are reaped at once, never zombies
    signal.signal(signal.SIGINT, signal.SIG_IGN)        # Ctrl-C is the report's to handle: it closes our input
    out = sys.stdout
    out.write(json.dumps({"ready": imported}) + "\n")
    out.flush()
    for line in sys.stdin:
        if line.strip():
            out.write(json.dumps({"pid": _fork(json.loads(line))}) + "\n")
            out.flush()


if __name__ == "__main__":
    serve(sys.argv[1:])
