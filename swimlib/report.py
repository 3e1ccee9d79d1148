"""Render the numbered notebooks with papermill into ``reports/<name>/`` (executed notebooks, HTML, figures, results).

Each notebook gets two parameters: ``config`` (the resolved run configuration, a dict) and ``run_dir`` (the folder
where it reads and writes its artefacts). Rendering happens in a temporary folder beside the target that replaces
the previous report only when every notebook succeeded, so a failed run never overwrites a good report.

The kernels talk to papermill over CurveZMQ-encrypted sockets (:class:`ReportKernelManager`), so ipykernel has
no reason to warn about plain-text TCP. On POSIX they are forked from a process that has already imported what the
notebooks import (:mod:`swimlib.forkserver`). Progress: a tqdm bar over the notebooks
(:func:`swimlib.progress.progress`) and one log line per notebook (logger ``swimlib.report``).
"""
from __future__ import annotations

import contextlib
import logging
import os
import sys
import time
from pathlib import Path

from jupyter_client.manager import AsyncKernelManager
from traitlets import default

from swimlib import config as config_mod
from swimlib import runfolder
from swimlib.errors import SwimlibError
from swimlib.paths import NOTEBOOK_DIR, REPORTS_DIR
from swimlib.progress import progress

logger = logging.getLogger(__name__)
#: the kernels' numerics are small per-frame systems: BLAS threads only cost time (defaults for every kernel)
KERNEL_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
#: the kernels draw with the backend of a notebook in Jupyter, whatever MPLBACKEND says in this process (Agg under
#: the tests): a figure a cell leaves open or shows with ``plt.show()`` is in the report as in JupyterLab
KERNEL_MPLBACKEND = "module://matplotlib_inline.backend_inline"


def kernel_env(base=None) -> dict:
    """The environment of a report kernel: ``base`` (default this process') with :data:`KERNEL_ENV` where unset and
    the inline backend."""
    env = dict(base or os.environ)
    for key, value in KERNEL_ENV.items():
        env.setdefault(key, value)
    env["MPLBACKEND"] = KERNEL_MPLBACKEND
    return env


class ReportKernelManager(AsyncKernelManager):
    """The kernel manager of report rendering. Its kernels get :data:`KERNEL_ENV` (unless set) and draw inline
    (:data:`KERNEL_MPLBACKEND`); with :attr:`fork_server` set they are forked from it (:mod:`swimlib.forkserver`).
    Quiet, for two reasons that are not the user's business:

    - it provisions CurveZMQ keys when the kernelspec supports them (ipykernel does): jupyter_client's
      ``transport_encryption = "auto"``, so the messages are encrypted and ipykernel does not warn that it is
      "running over TCP without encryption";
    - at shutdown (every cell has finished) it does not first send SIGINT: jupyter_client interrupts the kernel
      before asking it to shut down, and an idle ipykernel that catches the signal logs "KeyboardInterrupt caught in
      kernel" as an error. The shutdown request follows as usual, and a kernel that does not exit is still killed.

    :func:`_execute` ends each kernel at once when every output has arrived (nbclient's
    ``shutdown_kernel="immediate"``: a report kernel holds nothing to save) instead of waiting for a graceful exit
    that costs each kernel about 0.6 s of CPU (tearing down numpy, scipy, matplotlib, pandas and IPython).
    """

    @default("transport_encryption")
    def _transport_encryption_default(self):
        return "auto"

    #: a :class:`swimlib.forkserver.ForkServer` to fork the kernels from (set on the subclass :func:`render` makes)
    fork_server = None

    async def _async_pre_start_kernel(self, **kw):
        if self.provisioner is None and self.fork_server is not None:
            import uuid

            from swimlib import forkserver

            self.kernel_id = self.kernel_id or kw.pop("kernel_id", None) or str(uuid.uuid4())
            self.provisioner = forkserver.provisioner(self.fork_server, self.kernel_id, self.kernel_spec, self)
        return await super()._async_pre_start_kernel(**dict(kw, env=kernel_env(kw.get("env"))))

    async def _async_interrupt_kernel(self):
        if self.shutting_down:          # set by shutdown_kernel before it interrupts: nothing is left to interrupt
            return
        await super()._async_interrupt_kernel()


class ReportError(SwimlibError, RuntimeError):
    """A notebook failed while rendering a report."""


def notebooks(directory=NOTEBOOK_DIR) -> list:
    """The numbered notebooks (``01_*.ipynb`` ...) in order."""
    return sorted(p for p in Path(directory).glob("[0-9][0-9]_*.ipynb"))


def _describe_failure(nb_path: Path, exc: Exception) -> str:
    cell = getattr(exc, "exec_count", None)
    ename = getattr(exc, "ename", type(exc).__name__)
    evalue = getattr(exc, "evalue", str(exc))
    where = f"cell [{cell}]" if cell is not None else "a cell"
    return f"notebook {nb_path.name} failed in {where}: {ename}: {evalue}".strip()


def _to_html(nb_file: Path, exporter=None) -> None:
    import nbformat
    from nbconvert import HTMLExporter

    body, _ = (exporter or HTMLExporter()).from_notebook_node(nbformat.read(nb_file, as_version=4))
    nb_file.with_suffix(".html").write_text(body)


def _execute(nb: Path, out: Path, run_cfg: dict, work: Path, manager=ReportKernelManager) -> float:
    """Run one notebook with papermill into ``out`` (kernel manager class ``manager``); returns the seconds it
    took."""
    import papermill

    t0 = time.perf_counter()
    try:
        # saved when it ends (and on an error), not after every cell: each save re-encodes the whole notebook
        papermill.execute_notebook(str(nb), str(out), parameters={"config": run_cfg, "run_dir": str(work)},
                                   cwd=str(work), progress_bar=False, kernel_name="python3",
                                   kernel_manager_class=manager, request_save_on_cell_execute=False,
                                   shutdown_kernel="immediate")
    except Exception as exc:  # noqa: BLE001 - papermill wraps any cell error
        target = Path(run_cfg["run_dir"])
        raise ReportError(_describe_failure(nb, exc) + f". The previous report in {target} is untouched; "
                          f"the partial output is in {target.with_name(target.name + '.failed')}.") from exc
    return time.perf_counter() - t0


class _HtmlWriter:
    """Converts executed notebooks to HTML in one background thread (nbconvert's import and templates included),
    while the next notebook's kernel computes: the rendering process is otherwise idle."""

    def __init__(self):
        from concurrent.futures import ThreadPoolExecutor

        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="swimlib-html")
        self._exporter = None
        self._jobs = []

    def _convert(self, nb_file: Path) -> None:
        if self._exporter is None:
            from nbconvert import HTMLExporter

            self._exporter = HTMLExporter()           # built once: its templates load in about 0.3 s
        _to_html(nb_file, self._exporter)

    def submit(self, nb_file: Path) -> None:
        self._jobs.append(self._pool.submit(self._convert, nb_file))

    def wait(self) -> None:
        """Wait for every conversion; re-raise the first failure."""
        try:
            for job in self._jobs:
                job.result()
        finally:
            self._pool.shutdown(wait=True)


def notebook_needs(nb_path: Path) -> tuple:
    """``(stage, seconds)`` of a notebook: the last pipeline stage it reads (the stage of its
    ``pipeline.prepare(config, run_dir, "<stage>")``, the way a notebook asks for the stages' files; None: it reads
    none, e.g. notebook 05) and how long it took when it was last executed (its papermill metadata; 0 if unknown)."""
    import json
    import re

    from swimlib.pipeline import STAGES

    nb = json.loads(Path(nb_path).read_text())
    code = "\n".join("".join(c.get("source", "")) for c in nb.get("cells", []) if c.get("cell_type") == "code")
    asked = re.findall(r"\b(?:prepare|ensure)\(\s*(?:config\s*,\s*run_dir\s*,\s*)?[\"'](\w+)[\"']", code)
    stages = [STAGES.index(name) for name in asked if name in STAGES]
    seconds = nb.get("metadata", {}).get("papermill", {}).get("duration")
    return (STAGES[max(stages)] if stages else None), float(seconds or 0.0)


@contextlib.contextmanager
def _without_unused_format_checker():
    """Import nbformat (papermill, nbconvert) without ``rfc3987_syntax``: jsonschema registers it as the optional
    checker of the "iri" string formats, which no notebook schema of nbformat uses, and it builds a Lark grammar at
    import (about 1.7 s of CPU on every report). It stays importable afterwards."""
    blocked = "rfc3987_syntax" not in sys.modules
    if blocked:
        sys.modules["rfc3987_syntax"] = None            # ``import rfc3987_syntax`` raises ImportError meanwhile
    try:
        yield
    finally:
        if blocked and "rfc3987_syntax" in sys.modules and sys.modules["rfc3987_syntax"] is None:
            del sys.modules["rfc3987_syntax"]


#: result files of notebooks (not of pipeline stages) that a new report of the same name takes from the previous
#: one: each is used only after its own manifest check (``swimlib.simulation.store``, ``uncertainty.run_study``)
REUSABLE = ("simulations", "uncertainty.json", "uncertainty.csv", "manifest_uncertainty.json")


def _adopt_previous(run_cfg: dict, previous: Path, work: Path) -> list:
    """Take from the previous report in ``previous`` what is still valid for ``run_cfg``: the pipeline's stages whose
    manifests match (:func:`swimlib.pipeline.adopt`) and the notebooks' kept results (:data:`REUSABLE`, checked by
    their own manifests when a notebook reads them). Returns what was taken."""
    from swimlib import pipeline

    if not (previous / "config.json").is_file():
        return []
    taken = pipeline.adopt(run_cfg, work, [previous])
    for name in REUSABLE:
        if (previous / name).exists():
            runfolder.copy_into(previous / name, work / name)
            taken.append(name)
    return taken


@contextlib.contextmanager
def _report_kernels():
    """The kernel manager class of one report: kernels forked from a :class:`swimlib.forkserver.ForkServer` that
    preloads the notebooks' imports while this process imports papermill and runs the stages (each kernel then skips
    about 1.5 s of CPU), or started the normal way where forking is not available or turned off."""
    from swimlib import forkserver

    server = None
    if forkserver.available():
        try:
            server = forkserver.ForkServer(env=kernel_env())
        except OSError as exc:
            logger.warning("no kernel fork server (%s): kernels start the normal way", exc)
    try:
        yield (ReportKernelManager if server is None else
               type("ForkedReportKernelManager", (ReportKernelManager,), {"fork_server": server}))
    finally:
        if server is not None:
            server.close()


def render(cfg: dict, reports_dir=REPORTS_DIR, notebook_dir=NOTEBOOK_DIR, workers: int | None = None,
           reuse: bool = True) -> Path:
    """Execute every notebook for one resolved configuration; return the report folder.

    The pipeline's stages run here, once (in a thread), after taking from the previous report of this name whatever
    is still valid for ``cfg`` (``reuse``, :func:`_adopt_previous`: a rerun with nothing changed recomputes no
    stage, simulation or study). Up to ``workers`` notebooks (default: ``SWIMLIB_REPORT_WORKERS`` or 2) run at once,
    each in its own kernel, the longest first (its duration in the previous report, else in the committed notebook,
    :func:`notebook_needs`) among those whose inputs exist: a notebook that reads no stage (05) starts at once,
    beside the stages; the others start when the stages are done (they read the stages' files). Executed notebooks are
    converted to HTML in a background thread. Messages go to the ``swimlib.report`` logger.
    """
    from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait

    from swimlib import pipeline

    workers = max(1, int(workers or os.environ.get("SWIMLIB_REPORT_WORKERS", 2)))
    nbs = notebooks(notebook_dir)
    if not nbs:
        raise ReportError(f"no numbered notebooks (NN_*.ipynb) found in {notebook_dir}")
    reports_dir = Path(reports_dir)
    reports_dir.mkdir(parents=True, exist_ok=True)
    target = reports_dir / cfg["name"]
    needs = {}
    for nb in nbs:                 # the stage from the source, the duration from the previous report if there is one
        stage, seconds = notebook_needs(nb)
        if (target / nb.name).is_file():
            seconds = notebook_needs(target / nb.name)[1] or seconds
        needs[nb] = (stage, seconds)
    run_cfg = dict(cfg, run_dir=str(target))          # recorded as where the results end up
    started = time.perf_counter()
    with _report_kernels() as manager:        # forked from a preloaded process where possible
        with _without_unused_format_checker():
            import papermill  # noqa: F401 - imported once here, not in the threads (it imports nbformat, jsonschema)
        # the one folder helper of run folders and stages: the report replaces the previous one only when every
        # notebook succeeded; a failed attempt is kept as <name>.failed for reading
        with runfolder.staged(target, keep_failed=True) as work:
            config_mod.save(run_cfg, work / "config.json")
            if reuse:
                taken = _adopt_previous(run_cfg, target, work)
                if taken:
                    logger.info("[%s] taken from the previous report: %s", cfg["name"], ", ".join(taken))
            html = _HtmlWriter()
            stage_pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="swimlib-stages")
            pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="swimlib-notebook")
            bar = progress(None, desc=f"report {cfg['name']}", total=len(nbs), unit="notebook")
            try:
                stages = iter(pipeline.STAGES)
                stage = next(stages)
                running = {stage_pool.submit(pipeline.ensure, stage, run_cfg, work): stage}
                waiting, finished = list(nbs), 0
                stages_done = False
                while waiting or running:
                    ready = [nb for nb in waiting if needs[nb][0] is None or stages_done]
                    free = workers - sum(1 for what in running.values() if not isinstance(what, str))
                    for nb in sorted(ready, key=lambda nb: -needs[nb][1])[:max(free, 0)]:   # longest first
                        waiting.remove(nb)
                        running[pool.submit(_execute, nb, work / nb.name, run_cfg, work, manager)] = nb
                    done, _ = wait(running, return_when=FIRST_COMPLETED)    # a stage runs while notebooks wait
                    for job in done:
                        what = running.pop(job)
                        if isinstance(what, str):                                  # a stage
                            try:
                                job.result()
                            except SwimlibError as exc:
                                raise ReportError(
                                    f"stage '{what}' of the pipeline failed before the notebooks that need it ran "
                                    f"({', '.join(nb.stem for nb in waiting) or 'none left'}): {exc} The previous "
                                    f"report in {target} is untouched; the partial output is in {target.name}.failed."
                                ) from exc
                            stage = next(stages, None)
                            if stage is None:
                                stages_done = True
                                logger.info("[%s] stages done in %.1f s", cfg["name"], time.perf_counter() - started)
                            else:
                                running[stage_pool.submit(pipeline.ensure, stage, run_cfg, work)] = stage
                        else:                                                      # a notebook (a failure stops all)
                            seconds = job.result()
                            finished += 1
                            bar.update(1)
                            html.submit(work / what.name)
                            logger.info("[%s] %d/%d %s done in %.1f s", cfg["name"], finished, len(nbs), what.name,
                                        seconds)
            finally:
                bar.close()
                stage_pool.shutdown(wait=True, cancel_futures=True)
                pool.shutdown(wait=True, cancel_futures=True)  # notebooks not started yet are dropped
                html.wait()
    logger.info("[%s] report written to %s (%.1f s)", cfg["name"], target, time.perf_counter() - started)
    return target
