"""The whole chain on the embedded default trial: balance, oracle, determinism, result-file contract, failures."""
import json
import subprocess
import sys

import numpy as np
import pytest

from swimlib import config, pipeline
from swimlib.errors import ConfigError, TrialError
from swimlib.multibody import System, euler, kinematics
from swimlib.multibody.dynamics import inverse_dynamics


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    return pipeline.run(config.resolve(), tmp_path_factory.mktemp("runs") / "default")


@pytest.fixture(scope="module")
def loaded(run_dir):
    system = System.load(run_dir / "model.json")
    kin = pipeline.load_kinematics(run_dir)
    with np.load(run_dir / "hydrodynamics.npz") as hydro:
        force, moment = hydro["force_global_N"], hydro["moment_local_Nm"]
    state = kinematics.KinematicsResult(kin["time_s"], kin["q"], kin["qd"], kin["qdd"], kin["residual_max"],
                                        kin["iterations"], str(kin["driver"]))
    return system, state, force, moment, inverse_dynamics(system, state, force, moment)


def test_result_files_follow_the_contract(run_dir):
    for name in ("model.json", "kinematics.npz", "kinematics.csv", "fluid_forces.csv", "joint_loads.csv",
                 "summary.json", "config.json"):
        assert (run_dir / name).is_file(), name
    model = json.loads((run_dir / "model.json").read_text())
    assert [b["name"] for b in model["bodies"]][:4] == ["pelvis", "right_thigh", "right_leg", "right_foot"]
    assert model["gravity_m_s2"] == [0.0, 0.0, -9.81]
    kin = pipeline.load_kinematics(run_dir)
    n = kin["time_s"].size
    assert n == 240 and kin["q"].shape == (n, 16, 7) and kin["qd"].shape == kin["qdd"].shape == (n, 16, 6)
    csv = pipeline.read_csv(run_dir / "kinematics.csv")
    assert list(csv)[:4] == ["time_s", "cycle_pct", "hip_flexion_right_deg", "hip_flexion_left_deg"]
    assert csv["cycle_pct"][0] == 0 and csv["cycle_pct"][-1] == 100
    fluid = pipeline.read_csv(run_dir / "fluid_forces.csv")
    assert {"right_foot_FZ_N", "head_Mzeta_Nm", "pelvis_FX_N"} <= set(fluid)
    loads = pipeline.read_csv(run_dir / "joint_loads.csv")
    assert {"hip_right_force_N", "ankle_left_torque_Nm", "residual_FZ_N", "residual_MX_Nm"} <= set(loads)
    summary = json.loads((run_dir / "summary.json").read_text())
    assert len(summary["table7_1"]) == 6 and set(summary["stage_times_s"]) == {
        f"{s}_s" for s in pipeline.STAGES}
    assert summary["max_constraint_residual"] < 1e-10


def test_joint_loads_csv_is_the_documented_projection(run_dir, loaded):
    """torque column = -M_zeta of the proximal-on-distal moment in the proximal frame; force = |F|."""
    system, _, _, _, loads = loaded
    csv = pipeline.read_csv(run_dir / "joint_loads.csv")
    k = [j.name for j in system.joints].index("left_knee")
    np.testing.assert_allclose(csv["knee_left_torque_Nm"], -loads.moment_proximal[:, k, 2], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(csv["knee_left_force_N"], np.linalg.norm(loads.force_global[:, k], axis=1),
                               rtol=1e-5, atol=1e-6)


def test_whole_body_balance_on_the_trial(loaded):
    """Gravity + fluid + pelvis residual = rate of change of linear and angular momentum (about the origin)."""
    system, kin, force, moment, loads = loaded
    mass = np.array([b.mass for b in system.bodies])
    inertia = np.array([b.inertia_local for b in system.bodies])
    r, A = kin.q[..., :3], euler.rotation_matrix(kin.q[..., 3:])
    a, w, wd = kin.qdd[..., :3], kin.qd[..., 3:], kin.qdd[..., 3:]
    momentum_rate = np.einsum("b,nbi->ni", mass, a)
    weight = mass[None, :, None] * system.gravity
    external = (force + weight).sum(axis=1) + loads.residual_force_global
    scale = np.abs(momentum_rate).max() + np.abs(external).max()
    assert np.abs(external - momentum_rate).max() < 1e-8 * scale

    jw = np.einsum("bij,nbj->nbi", inertia, w)
    spin_rate_local = np.einsum("bij,nbj->nbi", inertia, wd) + np.cross(w, jw)
    spin_rate = np.einsum("nbij,nbj->nbi", A, spin_rate_local)
    angular_rate = (np.cross(r, mass[None, :, None] * a) + spin_rate).sum(axis=1)
    moment_global = np.einsum("nbij,nbj->nbi", A, moment)
    torque = (np.cross(r, force + weight) + moment_global).sum(axis=1)
    torque += np.cross(r[:, 0], loads.residual_force_global) + loads.residual_moment_global
    scale = np.abs(angular_rate).max() + np.abs(torque).max()
    assert np.abs(torque - angular_rate).max() < 1e-8 * scale


def test_pinocchio_agrees_on_the_trial(loaded):
    from swimlib.multibody import oracle

    system, kin, force, moment, loads = loaded
    ref = oracle.pinocchio_joint_loads(system, kin, force, moment)
    # the README's claim: agreement to better than 1e-9 N and N m (two formulations: RNEA and Eq. 4-25)
    assert np.abs(ref["moment_proximal"] - loads.moment_proximal).max() < 1e-9
    assert np.abs(ref["force_global"] - loads.force_global).max() < 1e-9
    assert np.abs(ref["residual_force_global"] - loads.residual_force_global).max() < 1e-9
    assert np.abs(ref["residual_moment_global"] - loads.residual_moment_global).max() < 1e-9


def _without_timings(path):
    if path.name == "summary.json":
        data = json.loads(path.read_text())
        data.pop("stage_times_s")
        return data
    if path.name == "hydrodynamics_summary.json":
        data = json.loads(path.read_text())
        data.pop("engine_s")
        return data
    if path.name.startswith("manifest_"):   # the digests of the two files with timings differ, all else is equal
        data = json.loads(path.read_text())
        for part in ("inputs_sha256", "outputs_sha256"):
            for name in ("summary.json", "hydrodynamics_summary.json"):
                data[part].pop(name, None)
        return data
    return path.read_bytes()


def test_two_runs_give_identical_result_files(run_dir, tmp_path):
    second = pipeline.run(json.loads((run_dir / "config.json").read_text()), tmp_path / "again")
    names = sorted(p.name for p in run_dir.iterdir() if p.is_file() and p.suffix in (".csv", ".json", ".npz"))
    assert names == sorted(p.name for p in second.iterdir() if p.is_file() and p.suffix in (".csv", ".json", ".npz"))
    for name in names:
        if name.endswith(".npz"):
            with np.load(run_dir / name) as a, np.load(second / name) as b:
                assert a.files == b.files
                for key in a.files:
                    np.testing.assert_array_equal(a[key], b[key], err_msg=f"{name}:{key}")
        elif name != "config.json":
            assert _without_timings(run_dir / name) == _without_timings(second / name), name


BACKGROUND_RUN = """
import logging, sys, time
from swimlib import config, pipeline
logging.basicConfig(level=logging.DEBUG, format="%(message)s")
real = pipeline.save_residual_analysis
def late(*args):              # the file appears while stages 2-4 run; the task ends after them
    path = real(*args)
    time.sleep(1.0)
    return path
pipeline.save_residual_analysis = late        # the forked child runs what the parent has
pipeline.run(config.resolve(), sys.argv[1])
def broken(*args):
    raise RuntimeError("injected failure in the background")
pipeline.save_residual_analysis = broken
try:
    pipeline.run(config.resolve(), sys.argv[2])
except RuntimeError as error:
    print("raised:", error, "| child traceback:", "broken" in str(error.__cause__))
"""


def test_the_background_residual_analysis_gives_the_same_files_and_its_errors(tmp_path):
    """`run` computes stage 1's residual analysis in a forked process (in a fresh interpreter: one thread); the
    files, manifests included, equal those of the run in line, although the file appears during a later stage and
    the task ends after the last; an error there fails the run, with the child's traceback, and leaves no folder."""
    inline = pipeline.run(config.resolve(), tmp_path / "inline", parallel=False)
    done = subprocess.run([sys.executable, "-c", BACKGROUND_RUN, str(tmp_path / "background"),
                           str(tmp_path / "failed")], capture_output=True, text=True, check=True)
    assert done.stderr.count("residual analysis runs in a background process") == 2, done.stderr
    assert "raised: injected failure in the background | child traceback: True" in done.stdout
    assert not (tmp_path / "failed").exists()
    names = sorted(str(p.relative_to(inline)) for p in inline.rglob("*") if p.is_file())
    assert names == sorted(str(p.relative_to(tmp_path / "background"))
                           for p in (tmp_path / "background").rglob("*") if p.is_file())
    for name in names:
        assert _without_timings(inline / name) == _without_timings(tmp_path / "background" / name), name


def test_a_failed_run_leaves_the_previous_result_untouched(run_dir, tmp_path):
    target = tmp_path / "keep"
    target.mkdir()
    (target / "summary.json").write_text("previous good result")
    cfg = config.resolve({"dynamic": str(tmp_path / "no_such_trial.tsv")})
    with pytest.raises(TrialError, match="no_such_trial.tsv"):
        pipeline.run(cfg, target)
    assert (target / "summary.json").read_text() == "previous good result"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep"]     # no temporary folder left behind


def test_cycle_outside_the_trial_is_named(tmp_path):
    cfg = config.resolve({"cycle_start": 100.0, "cycle_end": 102.0})
    with pytest.raises(ConfigError, match="outside the dynamic trial"):
        pipeline.run(cfg, tmp_path / "x")
