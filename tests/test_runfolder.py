"""Run folders that never serve stale results: manifests, atomic stages, reuse across a sweep, bad folders."""
import json
import logging
import shutil

import numpy as np
import pytest

from swimlib import __version__, config, pipeline, runfolder
from swimlib.errors import ConfigError


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    """A run folder with stages 1-2 done for the default configuration (copied by each test)."""
    folder = tmp_path_factory.mktemp("base") / "run"
    pipeline.ensure("kinematics", config.resolve(), folder)
    return folder


@pytest.fixture
def folder(base, tmp_path):
    out = tmp_path / "run"
    shutil.copytree(base, out)
    return out


@pytest.fixture
def counter(monkeypatch):
    """How many times each stage function ran."""
    counts = {stage: 0 for stage in pipeline.STAGES}
    for stage, fn in list(pipeline.STAGE_FUNCTIONS.items()):
        def wrapped(cfg, run_dir, out_dir=None, _fn=fn, _stage=stage, **options):
            counts[_stage] += 1
            return _fn(cfg, run_dir, out_dir, **options)
        monkeypatch.setitem(pipeline.STAGE_FUNCTIONS, stage, wrapped)
    return counts


def test_a_new_fluid_coefficient_reruns_stages_3_and_4_only(folder, counter):
    """Notebook 03 with Ca=0.651, then Ca=0.831, Cn=1.19 in the same folder, then notebook 04."""
    mtimes = {n: (folder / n).stat().st_mtime_ns for n in ("model.json", "markers_processed.npz", "kinematics.npz")}
    cfg, _ = pipeline.prepare({"Ca": 0.651}, folder, "hydrodynamics")
    first = (folder / "fluid_forces.csv").read_bytes()
    assert counter == {"markers": 0, "kinematics": 0, "hydrodynamics": 1, "inverse_dynamics": 0}
    pipeline.prepare({"Ca": 0.651}, folder, "hydrodynamics")          # up to date: nothing reruns
    assert counter["hydrodynamics"] == 1
    pipeline.prepare({"Ca": 0.651}, folder, "inverse_dynamics")
    loads_first = pipeline.read_csv(folder / "joint_loads.csv")
    cfg, _ = pipeline.prepare({"Ca": 0.831, "Cn": 1.19}, folder, "hydrodynamics")
    assert counter == {"markers": 0, "kinematics": 0, "hydrodynamics": 2, "inverse_dynamics": 1}
    assert not (folder / pipeline.manifest_name("inverse_dynamics")).exists()   # stage 4 is stale now
    assert (folder / "fluid_forces.csv").read_bytes() != first
    pipeline.prepare({"Ca": 0.831, "Cn": 1.19}, folder, "inverse_dynamics")
    assert counter == {"markers": 0, "kinematics": 0, "hydrodynamics": 2, "inverse_dynamics": 2}
    assert {n: (folder / n).stat().st_mtime_ns for n in mtimes} == mtimes       # stages 1-2 untouched
    manifest = json.loads((folder / pipeline.manifest_name("hydrodynamics")).read_text())
    assert manifest["config"]["Ca"] == 0.831 and manifest["config"]["Cn"] == 1.19
    loads = pipeline.read_csv(folder / "joint_loads.csv")
    assert np.abs(loads["hip_right_force_N"] - loads_first["hip_right_force_N"]).max() > 0.5
    with np.load(folder / "hydrodynamics.npz") as hydro:   # the forces really are the new coefficients' forces
        drag_new = hydro["body_force_normal_N"]
    pipeline.prepare({"Ca": 0.651, "Cn": 1.077}, folder, "hydrodynamics")
    with np.load(folder / "hydrodynamics.npz") as hydro:
        drag_old = hydro["body_force_normal_N"]
    # normal drag is linear in Cn (thesis Eq. 6-1): the rerun forces are the new coefficient's, not stale ones
    np.testing.assert_allclose(drag_new, drag_old * 1.19 / 1.077, rtol=1e-12, atol=1e-9)


def test_a_failed_stage_leaves_no_manifest_and_reruns(folder, counter, monkeypatch):
    real = pipeline.STAGE_FUNCTIONS["hydrodynamics"]

    def broken(cfg, run_dir, out_dir=None):
        real(cfg, run_dir, out_dir)          # writes fluid_forces.csv, then dies
        raise RuntimeError("injected failure after writing the forces")

    monkeypatch.setitem(pipeline.STAGE_FUNCTIONS, "hydrodynamics", broken)
    with pytest.raises(RuntimeError, match="injected"):
        pipeline.ensure("hydrodynamics", config.resolve(), folder)
    assert not (folder / pipeline.manifest_name("hydrodynamics")).exists()
    assert not (folder / "fluid_forces.csv").exists()                  # nothing half-written in the run folder
    assert [p.name for p in folder.iterdir() if p.name.startswith(".")] == []
    monkeypatch.setitem(pipeline.STAGE_FUNCTIONS, "hydrodynamics", real)
    assert pipeline.ensure("hydrodynamics", config.resolve(), folder) == ["hydrodynamics"]
    assert pipeline.stale_reason("hydrodynamics", config.resolve(), folder) is None


def test_an_interrupted_move_never_counts_as_done(folder):
    """Files moved in but no manifest (killed between the moves): the stage is not done."""
    cfg = config.resolve()
    pipeline.ensure("hydrodynamics", cfg, folder)
    (folder / pipeline.manifest_name("hydrodynamics")).unlink()
    (folder / ".stage-hydrodynamics.killed").mkdir()             # what a killed process leaves behind
    assert "missing" in pipeline.stale_reason("hydrodynamics", cfg, folder)
    assert pipeline.ensure("hydrodynamics", cfg, folder) == ["hydrodynamics"]
    assert not (folder / ".stage-hydrodynamics.killed").exists()


@pytest.mark.parametrize("spoil, why", [
    (lambda m: dict(m, swimlib_version="0.0.1"), "written by swimlib 0.0.1"),
    (lambda m: dict(m, swimlib_code_sha256="0" * 64), "code has changed"),
    (lambda m: {"something": "else"}, "not a swimlib manifest"),
    (lambda m: dict(m, stage="hydrodynamics"), "not a swimlib manifest"),
])
def test_a_foreign_manifest_reruns_the_stale_stages_with_one_line_why(folder, counter, caplog, spoil, why):
    path = folder / pipeline.manifest_name("kinematics")
    path.write_text(json.dumps(spoil(json.loads(path.read_text()))))
    with caplog.at_level(logging.INFO, logger="swimlib"):
        pipeline.ensure("hydrodynamics", config.resolve(), folder)
    lines = [r.getMessage() for r in caplog.records]
    assert len(lines) == 1 and why in lines[0] and "stages 2-3" in lines[0], lines
    assert counter == {"markers": 0, "kinematics": 1, "hydrodynamics": 1, "inverse_dynamics": 0}


def test_an_edited_result_file_or_trial_makes_its_stage_stale(folder, tmp_path):
    cfg = config.resolve()
    assert pipeline.stale_reason("kinematics", cfg, folder) is None
    with (folder / "kinematics.csv").open("a") as handle:
        handle.write("0\n")
    assert "kinematics.csv" in pipeline.stale_reason("kinematics", cfg, folder)
    trial = tmp_path / "static.tsv"
    trial.write_bytes(open(cfg["static"], "rb").read() + b"\n")
    reason = pipeline.stale_reason("markers", config.resolve({"static": str(trial)}), folder)
    assert "static" in reason


def test_continuing_a_fresh_folder_logs_nothing(tmp_path, caplog):
    """Notebook 02 after 01: stage 2 has simply not run yet, nothing to explain."""
    cfg = config.resolve()
    with caplog.at_level(logging.INFO, logger="swimlib"):
        pipeline.ensure("markers", cfg, tmp_path / "run")
        pipeline.ensure("kinematics", cfg, tmp_path / "run")
    assert caplog.records == []


def test_a_notebook_config_with_an_unknown_key_names_it_and_the_valid_ones(tmp_path):
    with pytest.raises(ConfigError) as info:
        pipeline.prepare({"Caa": 0.7}, tmp_path / "run", "markers")
    message = str(info.value)
    assert "'Caa'" in message and "did you mean 'Ca'" in message and "cutoff" in message
    assert not (tmp_path / "run").exists()


def test_the_interactive_default_run_dir_is_runs_name(monkeypatch, tmp_path):
    monkeypatch.setattr(pipeline, "runs_dir", lambda: tmp_path / "runs")
    monkeypatch.setattr(pipeline, "ensure", lambda stage, cfg, run_dir: None)
    _, run_dir = pipeline.prepare({"name": "trialA"}, "", "markers")
    assert run_dir == tmp_path / "runs" / "trialA"
    _, again = pipeline.prepare({"name": "trialA"}, None, "inverse_dynamics")
    assert again == run_dir                               # one folder shared by every notebook


def test_a_sweep_over_a_fluid_coefficient_reuses_stages_1_and_2(tmp_path, counter):
    cfgs = config.expand({"Ca": ["0.6", "0.7"]})
    first = pipeline.run(cfgs[0], tmp_path / cfgs[0]["name"])
    second = pipeline.run(cfgs[1], tmp_path / cfgs[1]["name"], reuse=[first])
    assert counter == {"markers": 1, "kinematics": 1, "hydrodynamics": 2, "inverse_dynamics": 2}
    summary = json.loads((second / "summary.json").read_text())
    assert summary["reused_stages"] == ["markers", "kinematics"]
    for stage in pipeline.STAGES:               # the reused folder is as valid as a fresh one
        assert pipeline.stale_reason(stage, cfgs[1], second) is None
    assert (first / "kinematics.npz").read_bytes() == (second / "kinematics.npz").read_bytes()
    assert (first / "fluid_forces.csv").read_bytes() != (second / "fluid_forces.csv").read_bytes()


def test_a_report_folder_adopts_the_stages_a_sweep_does_not_change(base, tmp_path, counter):
    cfg = config.resolve({"Ca": 0.7})
    work = tmp_path / "report"
    assert pipeline.adopt(cfg, work, [tmp_path / "nowhere", base]) == ["markers", "kinematics"]
    assert pipeline.ensure("inverse_dynamics", cfg, work) == ["hydrodynamics", "inverse_dynamics"]
    assert counter == {"markers": 0, "kinematics": 0, "hydrodynamics": 1, "inverse_dynamics": 1}
    assert pipeline.adopt(config.resolve({"frames": 120}), tmp_path / "other", [base]) == ["markers"]


def test_staged_replaces_the_target_only_on_success(tmp_path):
    target = tmp_path / "out"
    with runfolder.staged(target) as work:
        (work / "a.txt").write_text("one")
    with pytest.raises(ValueError):
        with runfolder.staged(target) as work:
            (work / "a.txt").write_text("two")
            raise ValueError("boom")
    assert (target / "a.txt").read_text() == "one"
    with pytest.raises(ValueError):
        with runfolder.staged(target, keep_failed=True) as work:
            (work / "a.txt").write_text("three")
            raise ValueError("boom")
    assert (tmp_path / "out.failed" / "a.txt").read_text() == "three"
    with runfolder.staged(target) as work:
        (work / "a.txt").write_text("four")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    assert (target / "a.txt").read_text() == "four"


def test_manifest_records_version_keys_and_inputs(folder):
    manifest = json.loads((folder / pipeline.manifest_name("kinematics")).read_text())
    assert manifest["swimlib_version"] == __version__ and manifest["stage"] == "kinematics"
    assert set(manifest["config"]) == {"frames", "driver"}
    assert set(manifest["inputs_sha256"]) == set(pipeline.STAGE_INPUTS["kinematics"])
    markers = json.loads((folder / pipeline.manifest_name("markers")).read_text())
    assert {"static:static.tsv", "dynamic:dynamic.tsv"} <= set(markers["inputs_sha256"])


def test_leftovers_of_a_running_process_are_kept(tmp_path):
    """remove_leftovers removes what a dead process left and keeps a folder another live process is still writing
    (a notebook preparing the run folder while the report computes a stage in it)."""
    import os
    import subprocess
    import sys

    from swimlib import runfolder
    ended = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    dead = tmp_path / f".stage-kinematics.{int(ended.stdout)}.abc"
    alive = tmp_path / f".stage-markers.{os.getppid()}.def"
    own = runfolder.scratch(tmp_path, "stage-hydrodynamics")
    for path in (dead, alive):
        path.mkdir()
    assert str(os.getpid()) in own.name
    assert runfolder.remove_leftovers(tmp_path, "stage-") == [dead.name]
    assert alive.is_dir() and own.is_dir()
