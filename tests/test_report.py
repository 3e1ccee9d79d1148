"""Quiet progress: report kernels that do not warn, a progress helper, stage messages through logging."""
import logging

import nbformat
import pytest

from swimlib import config, pipeline, progress, report


def test_a_report_kernel_runs_encrypted_and_quietly(tmp_path, capfd):
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("config = {}\nrun_dir = ''", metadata={
        "tags": ["parameters"]}), nbformat.v4.new_code_cell("print(run_dir, 6 * 7)")])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    source = tmp_path / "01_tiny.ipynb"
    nbformat.write(nb, source)
    seconds = report._execute(source, tmp_path / "out.ipynb", {"run_dir": str(tmp_path)}, tmp_path)
    out = nbformat.read(tmp_path / "out.ipynb", as_version=4)
    assert out.cells[-1].outputs[0]["text"] == f"{tmp_path} 42\n" and seconds > 0
    captured = capfd.readouterr()                       # the kernel process writes to this process' stderr
    assert "without encryption" not in captured.err and "KeyboardInterrupt" not in captured.err, captured.err
    assert report.ReportKernelManager().transport_encryption == "auto"


def _last_cell_outputs(tmp_path, code: str) -> list:
    """Execute a two-cell notebook (parameters, then ``code``) as a report does; the outputs of its last cell."""
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("config = {}\nrun_dir = ''", metadata={
        "tags": ["parameters"]}), nbformat.v4.new_code_cell(code)])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, tmp_path / "01_tiny.ipynb")
    report._execute(tmp_path / "01_tiny.ipynb", tmp_path / "out.ipynb", {"run_dir": str(tmp_path)}, tmp_path)
    return nbformat.read(tmp_path / "out.ipynb", as_version=4).cells[-1].outputs


def test_a_report_kernel_is_ended_when_done_with_every_output_kept(tmp_path):
    """The kernel is stopped at once after the last cell (no graceful exit to wait for): the outputs of the last
    cell, printed and displayed just before the end, are all in the executed notebook."""
    outputs = _last_cell_outputs(tmp_path, "import time\nfrom IPython.display import display\ntime.sleep(0.2)\n"
                                           "print('printed')\ndisplay({'shown': 1})\n6 * 7")
    assert [o.get("text") or o["data"]["text/plain"] for o in outputs] == ["printed\n", "{'shown': 1}", "42"]


def test_report_kernels_draw_inline_whatever_this_process_uses(tmp_path, monkeypatch):
    """A figure shown with plt.show() (notebook 05) is in the executed notebook also when MPLBACKEND is Agg here;
    the BLAS thread defaults reach the kernel, a value set here is kept."""
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.setenv("OMP_NUM_THREADS", "2")
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    outputs = _last_cell_outputs(tmp_path, "import os\nimport matplotlib.pyplot as plt\nplt.plot([0, 1], [1, 0])\n"
                                           "plt.show()\nprint(os.environ['OPENBLAS_NUM_THREADS'], "
                                           "os.environ['OMP_NUM_THREADS'])")
    assert any("image/png" in o.get("data", {}) for o in outputs)
    assert [o["text"] for o in outputs if o.get("output_type") == "stream"] == ["1 2\n"]


# ----------------------------------------------------------------------------- kernels forked from a fork server
@pytest.fixture
def forked():
    """A report kernel manager class whose kernels come from a fork server that preloads pandas, pyplot and
    ipykernel, and the server."""
    from swimlib import forkserver
    if not forkserver.available():
        pytest.skip("no os.fork here")
    server = forkserver.ForkServer(env=report.kernel_env(),
                                   preload=("pandas", "matplotlib.pyplot", "ipykernel.kernelapp"))
    yield type("Forked", (report.ReportKernelManager,), {"fork_server": server}), server
    server.close()


#: what a report kernel sees of itself; the same whether forked or started
INTROSPECT = ("import os, sys\nimport matplotlib.pyplot as plt\n"
              "print(os.getcwd(), os.environ['MPLBACKEND'], os.environ['OPENBLAS_NUM_THREADS'], sys.argv[0])\n"
              "print(os.getpgid(0) == os.getpid(), sys.path[0] != '')\n"
              "import pandas as pd\ndisplay(pd.DataFrame([range(30)], columns=[f'quantity_{k}' for k in range(30)]))\n"
              "plt.plot([0, 1], [1, 0])\nplt.show()\n_ = plt.plot([1, 0])")


def _run(tmp_path, code, manager):
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(code), nbformat.v4.new_code_cell("6 * 7")])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, tmp_path / "01_tiny.ipynb")
    report._execute(tmp_path / "01_tiny.ipynb", tmp_path / "out.ipynb", {"run_dir": str(tmp_path)}, tmp_path,
                    manager)
    return [[(o["output_type"], o.get("text") or o["data"].get("text/plain"), sorted(o.get("data", {})))
             for o in cell.outputs]
            for cell in nbformat.read(tmp_path / "out.ipynb", as_version=4).cells[-2:]]   # after papermill's


def test_a_forked_kernel_gives_the_outputs_of_a_started_one(tmp_path, forked, capfd):
    """Working folder, environment, own process group, a wide table (pandas must not think it is in a terminal),
    the inline figures (plt.show() and the figure left open at the end of the cell): all as in a kernel started from
    scratch; and no terminal-kernel notice on stderr."""
    manager, server = forked
    started = _run(tmp_path, INTROSPECT, report.ReportKernelManager)
    assert _run(tmp_path, INTROSPECT, manager) == started
    assert started[0][0][1].startswith(f"{tmp_path} {report.KERNEL_MPLBACKEND} 1 ") and started[0][0][1].endswith(
        "ipykernel_launcher.py\nTrue True\n")
    assert [kind for kind, _, _ in started[0][1:]] == ["display_data"] * 3
    assert started[1] == [("execute_result", "42", ["text/plain"])]
    err = capfd.readouterr().err
    assert "Ctrl-C will not work" not in err and "without encryption" not in err, err


def test_forked_kernels_end_with_their_server(forked):
    import asyncio
    import os
    import time

    manager, server = forked

    async def start():
        km = manager()
        await km.start_kernel()
        return km

    km = asyncio.run(start())
    pid = km.provisioner.pid
    assert km.provisioner.process.poll() is None and os.getpgid(pid) == pid
    server.close()
    deadline = time.monotonic() + 10          # ipykernel's parent poller looks once a second
    while km.provisioner.process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.1)
    assert km.provisioner.process.poll() is not None, "the kernel outlived its fork server"
    asyncio.run(km.shutdown_kernel(now=True))


def test_without_a_live_fork_server_kernels_start_the_normal_way(tmp_path, forked):
    manager, server = forked
    server.close()
    outputs = _run(tmp_path, "import os\nprint(os.getppid() == %d)" % __import__("os").getpid(), manager)
    assert outputs[0] == [("stream", "True\n", [])]      # our child, not the server's


def test_the_fork_server_can_be_turned_off(monkeypatch):
    from swimlib import forkserver
    monkeypatch.setenv("SWIMLIB_REPORT_FORK", "0")
    assert not forkserver.available()
    with report._report_kernels() as manager:
        assert manager is report.ReportKernelManager


def test_progress_yields_everything_and_stays_off_when_not_a_terminal(capsys):
    assert list(progress.progress(range(5), desc="sweep")) == [0, 1, 2, 3, 4]
    assert capsys.readouterr().err == ""                # pytest's stderr is not a terminal: no bar


def test_pipeline_stages_are_logged(tmp_path, caplog):
    with caplog.at_level(logging.INFO, logger="swimlib"):
        pipeline.run(config.resolve(), tmp_path / "run")
    assert [r.getMessage() for r in caplog.records if r.name == "swimlib.pipeline"] == \
        [f"[{k}/4] {stage} ..." for k, stage in enumerate(pipeline.STAGES, 1)]


def test_configure_logging_adds_one_handler():
    log = logging.getLogger("swimlib")
    before = list(log.handlers)
    try:
        progress.configure_logging()
        progress.configure_logging()
        added = [h for h in log.handlers if h not in before]
        assert len(added) <= 1 and log.level == logging.INFO
    finally:
        log.handlers[:] = before
        log.setLevel(logging.NOTSET)


@pytest.mark.parametrize("workers", [1, 2])
def test_render_workers_argument_is_validated(workers, tmp_path):
    with pytest.raises(report.ReportError, match="no numbered notebooks"):
        report.render(config.resolve(), reports_dir=tmp_path, notebook_dir=tmp_path, workers=workers)


# --------------------------------------------------------------------------- scheduling and reuse
def test_each_notebook_says_which_stage_it_reads():
    from swimlib.paths import NOTEBOOK_DIR

    needs = {nb.name[:2]: report.notebook_needs(nb) for nb in report.notebooks(NOTEBOOK_DIR)}
    assert {k: stage for k, (stage, _) in needs.items()} == {
        "01": "markers", "02": "kinematics", "03": "hydrodynamics", "04": "inverse_dynamics", "05": None,
        "06": "inverse_dynamics"}
    assert all(seconds > 0 for _, seconds in needs.values())          # the committed runs' papermill durations


def _fake_notebook(folder, name, code, seconds):
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell('config = {}\nrun_dir = ""', metadata={
        "tags": ["parameters"]}), nbformat.v4.new_code_cell(code)])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.metadata["papermill"] = {"duration": seconds}
    nbformat.write(nb, folder / name)


@pytest.fixture
def fake_run(tmp_path, monkeypatch):
    """Notebooks that are only copied (no kernel) and stages that only record: when each notebook started, which
    stages were done then, and how many notebooks ran at once."""
    import shutil
    import threading
    import time

    notebooks = tmp_path / "notebooks"
    notebooks.mkdir()
    _fake_notebook(notebooks, "01_first.ipynb", 'pipeline.prepare(config, run_dir, "markers")', 1.0)
    _fake_notebook(notebooks, "02_short.ipynb", 'pipeline.prepare(config, run_dir, "inverse_dynamics")', 2.0)
    _fake_notebook(notebooks, "03_long.ipynb", 'pipeline.prepare(config, run_dir, "hydrodynamics")', 9.0)
    _fake_notebook(notebooks, "04_free.ipynb", "print('reads no stage')", 5.0)
    log = {"started": [], "stages_done": [], "at_once": 0, "running": 0, "ran_stages": []}
    lock = threading.Lock()
    free_started = threading.Event()

    def ensure(stage, cfg, run_dir):
        if stage == pipeline.STAGES[0]:
            assert free_started.wait(10), "the notebook that reads no stage did not start beside the stages"
        time.sleep(0.05)
        log["ran_stages"].append(stage)
        with lock:
            log["stages_done"].append(stage)
        return [stage]

    def execute(nb, out, run_cfg, work, manager=None):
        with lock:
            log["started"].append((nb.name, list(log["stages_done"])))
            log["running"] += 1
            log["at_once"] = max(log["at_once"], log["running"])
        if nb.name == "04_free.ipynb":
            free_started.set()
        time.sleep(0.1)
        shutil.copy(nb, out)
        with lock:
            log["running"] -= 1
        return 0.1

    monkeypatch.setattr(pipeline, "ensure", ensure)
    monkeypatch.setattr(report, "_execute", execute)
    return notebooks, log


def test_notebooks_start_longest_first_once_their_stages_exist(tmp_path, fake_run):
    notebooks, log = fake_run
    target = report.render(config.resolve(), reports_dir=tmp_path / "reports", notebook_dir=notebooks, workers=2,
                           reuse=False)
    started = dict(log["started"])
    assert started["04_free.ipynb"] == []                     # beside the stages: it reads none
    for name in ("01_first.ipynb", "02_short.ipynb", "03_long.ipynb"):
        assert started[name] == list(pipeline.STAGES), name  # a notebook's prepare may not run beside a stage
    assert [name for name, _ in log["started"]][1:] == ["03_long.ipynb", "02_short.ipynb", "01_first.ipynb"]
    assert log["at_once"] == 2
    assert sorted(p.name for p in target.glob("*.html")) == sorted(p.with_suffix(".html").name
                                                                    for p in notebooks.glob("*.ipynb"))


def test_one_worker_runs_one_notebook_at_a_time(tmp_path, fake_run):
    notebooks, log = fake_run
    report.render(config.resolve(), reports_dir=tmp_path / "reports", notebook_dir=notebooks, workers=1, reuse=False)
    assert log["at_once"] == 1 and len(log["started"]) == 4


def test_a_rerun_takes_what_is_still_valid_from_the_previous_report(tmp_path, monkeypatch):
    """Stages whose manifests match and the notebooks' kept results (simulations, the uncertainty study) are
    copied from the previous report; another configuration reruns the stages it changes."""
    notebooks = tmp_path / "notebooks"
    notebooks.mkdir()
    _fake_notebook(notebooks, "01_keep.ipynb", "print('kept')", 1.0)
    import shutil

    def execute(nb, out, run_cfg, work, manager=None):
        shutil.copy(nb, out)
        return 0.0
    monkeypatch.setattr(report, "_execute", execute)
    cfg = config.resolve({"frames": 48, "plates": 4, "quads": 12})
    reports = tmp_path / "reports"
    first = report.render(cfg, reports_dir=reports, notebook_dir=notebooks)
    (first / "simulations" / "standard_crawl").mkdir(parents=True)
    (first / "simulations" / "standard_crawl" / "manifest.json").write_text("{}")
    manifests = {s: (first / pipeline.manifest_name(s)).read_text() for s in pipeline.STAGES}
    ran = []
    run_stage = pipeline.run_stage
    monkeypatch.setattr(pipeline, "run_stage", lambda stage, *a: ran.append(stage) or run_stage(stage, *a))
    again = report.render(cfg, reports_dir=reports, notebook_dir=notebooks)
    assert ran == [] and (again / "simulations" / "standard_crawl" / "manifest.json").read_text() == "{}"
    assert {s: (again / pipeline.manifest_name(s)).read_text() for s in pipeline.STAGES} == manifests
    report.render(dict(cfg, Cn=1.131), reports_dir=reports, notebook_dir=notebooks)
    assert ran == ["hydrodynamics", "inverse_dynamics"]      # stages 1-2 taken, 3-4 rerun with the new Cn
    ran.clear()
    report.render(cfg, reports_dir=reports, notebook_dir=notebooks, reuse=False)
    assert ran == list(pipeline.STAGES)


def test_the_iri_format_checker_is_skipped_while_importing_and_importable_afterwards():
    import subprocess
    import sys

    code = "\n".join([
        "import sys", "from swimlib import report", "with report._without_unused_format_checker():",
        "    import nbformat, papermill",
        "    print('rfc3987_syntax' in sys.modules and sys.modules['rfc3987_syntax'] is not None)",
        "import rfc3987_syntax", "print(nbformat.validator.get_validator() is not None)"])
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["False", "True"]       # not loaded by the imports, importable after, nbformat works
