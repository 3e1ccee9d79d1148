"""Monte Carlo uncertainty study: oracles for one sample, physical invariants of the perturbations, the file
contract, seeding, lost samples and bad input before any work."""
import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from swimlib import config, pipeline
from swimlib import uncertainty as unc
from swimlib.multibody import euler, kinematics

SMALL = {"frames": 48, "plates": 4, "quads": 12}


@pytest.fixture(scope="module")
def cfg():
    return config.resolve(dict(SMALL, name="unc"))


@pytest.fixture(scope="module")
def nominal_dir(cfg, tmp_path_factory):
    return pipeline.run(cfg, tmp_path_factory.mktemp("unc") / "nominal")


@pytest.fixture(scope="module")
def ctx(cfg, nominal_dir):
    return unc.Context(cfg, nominal_dir)


@pytest.fixture
def run_dir(nominal_dir, tmp_path):
    """A fresh copy of the nominal run (a study writes into its run folder)."""
    return shutil.copytree(nominal_dir, tmp_path / "run")


def test_the_nominal_parameter_set_reproduces_the_pipeline(ctx, nominal_dir):
    nominal = pipeline.read_csv(nominal_dir / "joint_loads.csv")
    bsip = {f"{g}_{row}": 1.0 for g in ("mass", "com", "inertia") for row in unc.bsip_rows()}
    for values in ({}, {"Ca": ctx.cfg["Ca"]}, bsip):
        out = unc.sample_columns(ctx, values)
        for name, column in nominal.items():       # joint_loads.csv keeps 6 significant digits
            np.testing.assert_allclose(out[name], column, rtol=5e-6, atol=5e-6 * np.abs(column).max(), err_msg=name)


def test_a_fluid_sample_equals_a_full_run_with_those_coefficients(cfg, ctx, tmp_path):
    direct = pipeline.read_csv(pipeline.run(dict(cfg, Ca=0.8, Cn=1.0, Ct=0.03), tmp_path / "direct") /
                               "joint_loads.csv")
    out = unc.sample_columns(ctx, {"Ca": 0.8, "Cn": 1.0, "Ct": 0.03})
    for name in unc.LOAD_COLUMNS:
        np.testing.assert_allclose(out[name], direct[name], rtol=5e-6, atol=5e-6 * np.abs(direct[name]).max())


def test_rescaled_fluid_components_equal_a_direct_swum_evaluation(cfg, ctx):
    from swimlib.swum.forces import fluid_forces
    from swimlib.swum.placement import place_cones, plate_motion

    coef = {"Cn": 1.15, "Ct": 0.03, "Ca": 0.5}
    plates = place_cones(ctx.system, n_plates=cfg["plates"], n_sides=cfg["quads"])
    direct = fluid_forces(plates, plate_motion(plates, ctx.kin.q, ctx.kin.qd, ctx.kin.qdd), rho=cfg["rho"], **coef)
    force, moment = unc.scaled_fluid(ctx.nominal_fluid(), cfg, coef)
    np.testing.assert_allclose(force, direct.force_global, rtol=1e-10, atol=1e-10 * np.abs(force).max())
    np.testing.assert_allclose(moment, direct.moment_local, rtol=1e-10, atol=1e-10 * np.abs(moment).max())
    assert np.abs(force - ctx.nominal_fluid().force_global).max() > 1.0       # the coefficients did change them


def test_bsip_factors_keep_the_total_mass_and_move_the_com_not_the_joint_centres(ctx):
    values = {"mass_Thigh": 1.1, "inertia_Leg": 0.9, "com_Thigh": 1.1, "com_AltPelvis": 0.9}
    system, shift = unc.perturbed_system(ctx, values)
    nominal = {b.name: b for b in ctx.system.bodies}
    assert system.total_mass == pytest.approx(ctx.system.total_mass, rel=1e-12)
    thigh = {b.name: b for b in system.bodies}["right_thigh"]
    renorm = system.bodies[0].mass / nominal["pelvis"].mass                 # an unchanged row: pure renormalisation
    assert renorm < 1 and thigh.mass == pytest.approx(1.1 * renorm * nominal["right_thigh"].mass)
    leg = {b.name: b for b in system.bodies}["left_leg"]
    np.testing.assert_allclose(leg.inertia_local, 0.9 * renorm * nominal["left_leg"].inertia_local)
    np.testing.assert_allclose(shift["left_thigh"], 0.1 * ctx.com_from_origin["left_thigh"])
    # a moved COM changes q (the COM trajectories) but not where the joint centres are: the markers define those
    kin = {}
    for label, (sysm, sh) in {"nominal": (ctx.system, None), "moved": (system, shift)}.items():
        motion, frames = pipeline.measured_motion(sysm, ctx.calibration, ctx.time_s, ctx.markers, ctx.window)
        if sh is not None:
            motion = kinematics.Motion(motion.time_s, motion.r_base + frames["pelvis"][1] @ sh["pelvis"],
                                       motion.p_base, motion.joint_angles)
        kin[label] = kinematics.kinematic_analysis(sysm, motion, ctx.times)
    names = ctx.system.body_names
    for joint_nominal, joint_moved in zip(ctx.system.joints, system.joints):
        k = names.index(joint_nominal.distal)
        centre = {}
        for label, joint in (("nominal", joint_nominal), ("moved", joint_moved)):
            q = kin[label].q[:, k]
            centre[label] = q[:, :3] + np.einsum("nij,j->ni", euler.rotation_matrix(q[:, 3:]), joint.point_distal)
        np.testing.assert_allclose(centre["moved"], centre["nominal"], atol=1e-8, err_msg=joint_nominal.name)
    moved_com = kin["moved"].q[:, names.index("right_thigh"), :3] - kin["nominal"].q[:, names.index("right_thigh"), :3]
    assert np.linalg.norm(moved_com, axis=1).min() == pytest.approx(np.linalg.norm(shift["right_thigh"]), rel=1e-6)


def test_the_noise_level_is_the_rms_of_raw_minus_processed():
    rng = np.random.default_rng(3)
    processed = rng.normal(size=(2000, 3, 3))
    raw = processed + rng.normal(size=processed.shape) * np.array([0.001, 0.002, 0.0005])[None, :, None]
    raw[10:20, 1] = np.nan
    level = unc.noise_level(raw, processed, slice(0, 2000))
    np.testing.assert_allclose(level, [0.001, 0.002, 0.0005], rtol=0.05)


def test_ranks_are_scipy_rankdata_ranks_ties_averaged():
    from scipy.stats import rankdata
    rng = np.random.default_rng(5)
    for x in (rng.normal(size=40), np.round(rng.normal(size=40)), np.zeros(5), np.array([3.0]), np.arange(6.0)[::-1]):
        np.testing.assert_array_equal(unc._ranks(x), rankdata(x))


def test_the_chunks_of_a_process_share_one_context_until_a_stage_changes(cfg, run_dir):
    first = unc.shared_context(cfg, run_dir)
    assert unc.shared_context(cfg, run_dir) is first
    assert unc.shared_context(dict(cfg, Ca=cfg["Ca"] + 0.1), run_dir) is not first       # another configuration
    again = unc.shared_context(cfg, run_dir)
    manifest = run_dir / pipeline.manifest_name("hydrodynamics")
    manifest.write_text(manifest.read_text().replace("{", '{"edited": 1, ', 1))       # another stage result
    assert unc.shared_context(cfg, run_dir) is not again


def test_the_study_files_follow_the_contract(cfg, run_dir):
    doc = unc.run_study(cfg, run_dir, samples=6, seed=5, vary=["fluid", "markers"], workers=1, progress=None)
    saved = json.loads((run_dir / "uncertainty.json").read_text())
    assert saved == doc and saved["samples"] == 6 and saved["seed"] == 5 and saved["samples_lost"] == 0
    assert saved["varied"]["groups"] == ["fluid", "markers"]
    assert {p["name"]: (p["low"], p["high"]) for p in saved["varied"]["parameters"]} == {
        "Ca": (0.472, 0.831), "Cn": (0.994, 1.192), "Ct": pytest.approx((0.027, 0.045)), "noise_factor": (1.0, 1.0)}
    assert set(saved["columns"]) == set(unc.LOAD_COLUMNS) == set(saved["sensitivity"])
    nominal = pipeline.read_csv(run_dir / "joint_loads.csv")
    for name, entry in saved["columns"].items():
        assert entry["peak_p5"] <= entry["peak_p50"] <= entry["peak_p95"]
        assert entry["p2p_p5"] <= entry["p2p_p50"] <= entry["p2p_p95"]
        assert entry["nominal_p2p"] == pytest.approx(np.ptp(nominal[name]))
        assert set(saved["sensitivity"][name]["spearman"]) == {"Ca", "Cn", "Ct"}     # noise factor is constant
    bands = pipeline.read_csv(run_dir / "uncertainty.csv")
    loads = [c for c in nominal if c not in ("time_s", "cycle_pct")]
    assert list(bands) == ["time_s", "cycle_pct"] + [f"{c}_p{q}" for c in loads for q in (5, 50, 95)]
    for c in loads:
        assert np.all(bands[f"{c}_p5"] <= bands[f"{c}_p50"]) and np.all(bands[f"{c}_p50"] <= bands[f"{c}_p95"])
    width = bands["hip_right_torque_Nm_p95"] - bands["hip_right_torque_Nm_p5"]
    assert width.max() > 1.0                  # Ca 0.47-0.83 moves the hip torque by newton-metres
    table = unc.table7_1_intervals(doc)
    assert list(table["joint"]) == ["hip", "hip", "knee", "knee", "ankle", "ankle"]
    assert table["thesis_torque_p2p_Nm"].tolist() == [105.37, 106.56, 68.49, 56.79, 13.59, 9.93]   # Table 7-1
    assert (table["torque_p2p_p5"] <= table["torque_p2p_p95"]).all()
    hip = unc.hip_comparison(doc)
    assert hip.loc[1, "nakashima_2015_Nm"] == 113.5 and hip.loc[1, "thesis_Nm"] == 106.56


def test_with_only_ca_varied_the_hip_torque_follows_ca(cfg, run_dir):
    doc = unc.run_study(cfg, run_dir, samples=5, seed=1, vary=["fluid"], workers=1, progress=None,
                        ranges={"Cn": (1.077, 1.077), "Ct": (0.036, 0.036)})
    assert list(doc["sensitivity"]["hip_right_torque_Nm"]["spearman"]) == ["Ca"]
    assert doc["sensitivity"]["hip_right_torque_Nm"]["spearman"]["Ca"] == pytest.approx(1.0)
    assert unc.sensitivity_ranking(doc).index[0] == "Ca"
    table = unc.sensitivity_table(doc)
    assert list(table.columns) == ["Ca"] and list(table.index) == list(unc.LOAD_COLUMNS)


def test_same_seed_same_files_and_draws_independent_of_chunking(cfg, run_dir, tmp_path):
    kwargs = dict(samples=4, vary=["fluid", "com"], workers=1, progress=None)
    unc.run_study(cfg, run_dir, seed=11, **kwargs)
    first = [(run_dir / f).read_bytes() for f in ("uncertainty.json", "uncertainty.csv")]
    unc.run_study(cfg, run_dir, seed=11, **kwargs)
    assert [(run_dir / f).read_bytes() for f in ("uncertainty.json", "uncertainty.csv")] == first
    unc.run_study(cfg, run_dir, seed=12, **kwargs)
    assert (run_dir / "uncertainty.json").read_bytes() != first[0]
    params = unc.plan(cfg)
    np.testing.assert_array_equal(unc.draw(params, 3, 7), unc.draw(params, 9, 7)[:3])


def test_a_study_is_reused_only_when_nothing_it_depends_on_changed(cfg, run_dir, monkeypatch):
    """reuse=True (notebook 06): the same study again reads its files; another seed, sample count, parameter range,
    an edited file or a rerun nominal stage runs it again; without reuse (the CLI) it always runs."""
    kwargs = dict(samples=3, seed=4, vary=["fluid"], workers=1, progress=None)
    first = unc.run_study(cfg, run_dir, reuse=True, **kwargs)
    files = {name: (run_dir / name).read_bytes() for name in unc.STUDY_FILES}
    evaluate, calls = unc.evaluate_chunk, []

    def counted(*args, **kw):
        calls.append(1)
        return evaluate(*args, **kw)
    monkeypatch.setattr(unc, "evaluate_chunk", counted)
    stats = {}
    again = unc.run_study(cfg, run_dir, reuse=True, stats=stats, **kwargs)
    assert again == first and json.dumps(again) == json.dumps(first)     # the same keys in the same order
    assert calls == [] and stats["reused"] is True
    assert {name: (run_dir / name).read_bytes() for name in unc.STUDY_FILES} == files
    for change in ({"seed": 5}, {"samples": 4}, {"ranges": {"Ct": (0.03, 0.04)}}, {}):
        calls.clear()
        if not change:                                      # an edited study file
            (run_dir / "uncertainty.csv").write_text("edited")
        doc = unc.run_study(cfg, run_dir, reuse=True, **{**kwargs, **change})
        assert calls, change
        assert unc.stale_reason(run_dir, unc.study_key(cfg, run_dir, unc.plan(cfg, ["fluid"], change.get("ranges")),
                                                       doc["samples_requested"], doc["seed"], ["fluid"])) is None
    calls.clear()
    (run_dir / pipeline.manifest_name("hydrodynamics")).unlink()  # stages 3-4 rerun: the nominal run is new
    unc.run_study(cfg, run_dir, reuse=True, **kwargs)
    assert calls
    calls.clear()
    unc.run_study(cfg, run_dir, **kwargs)                           # the CLI's default: always run
    assert calls


def test_a_failing_sample_and_a_lost_chunk_are_reported(cfg, run_dir, monkeypatch):
    real = unc.sample_columns

    def flaky(ctx, values, rng=None):
        if values["Ca"] == flaky.bad:
            raise RuntimeError("did not converge")
        return real(ctx, values, rng)

    flaky.bad = float(unc.draw(unc.plan(cfg, ["fluid"]), 8, 2)[3, 0])
    monkeypatch.setattr(unc, "sample_columns", flaky)
    doc = unc.run_study(cfg, run_dir, samples=8, seed=2, vary=["fluid"], workers=1, progress=None)
    assert (doc["samples"], doc["samples_requested"], doc["samples_lost"]) == (7, 8, 1)
    assert doc["lost"] == {"3": "RuntimeError: did not converge"}

    monkeypatch.setattr(unc, "sample_columns", real)
    real_chunk = unc.evaluate_chunk

    def dying(cfg, run_dir, names, rows, indices, seed, noise):
        if 0 in indices:
            raise OSError("worker died")
        return real_chunk(cfg, run_dir, names, rows, indices, seed, noise)

    monkeypatch.setattr(unc, "evaluate_chunk", dying)
    doc = unc.run_study(cfg, run_dir, samples=8, seed=2, vary=["fluid"], workers=1, progress=None)
    assert (doc["samples"], doc["samples_lost"]) == (6, 2)           # serial: 4 chunks of 2, the first lost
    assert doc["lost"] == {"0": "chunk lost: OSError: worker died", "1": "chunk lost: OSError: worker died"}


@pytest.mark.parametrize("kwargs, message", [
    ({"samples": 0}, "--samples"),
    ({"samples": -3}, "--samples"),
    ({"vary": ["fluid", "wind"]}, "unknown parameter group"),
    ({"ranges": {"Ca": (0.9, 0.5)}}, "low must not exceed high"),
    ({"ranges": {"Cx": (0.5, 0.9)}}, "unknown range"),
    ({"vary": ["fluid"], "ranges": {"mass": (0.9, 1.1)}}, "not varied"),
])
def test_bad_input_fails_before_any_work(cfg, tmp_path, kwargs, message):
    target = tmp_path / "never"
    with pytest.raises(unc.UncertaintyError, match=message):
        unc.run_study(cfg, target, **dict({"samples": 2, "workers": 1, "progress": None}, **kwargs))
    assert not target.exists()


def test_cli_bad_range_is_one_paragraph(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "swimlib", "uncertainty", "--set", f"run_dir={tmp_path / 'x'}",
                           "--range", "Cn=1.2,1.0"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.startswith("swimlib: error: --range Cn=1.2,1: low must not exceed high")
    assert not (tmp_path / "x").exists()


def test_cli_study_writes_both_files(tmp_path):
    out = tmp_path / "study"
    proc = subprocess.run([sys.executable, "-m", "swimlib", "uncertainty", "--set", "frames=48", "--set", "plates=4",
                           "--set", "quads=12", "--set", f"run_dir={out}", "--samples", "3", "--vary", "fluid",
                           "--seed", "4", "--workers", "1"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    doc = json.loads((out / "uncertainty.json").read_text())
    assert (doc["samples"], doc["seed"], doc["varied"]["groups"]) == (3, 4, ["fluid"])
    assert (out / "uncertainty.csv").is_file() and (out / "joint_loads.csv").is_file()
    assert "3 of 3 samples" in proc.stderr
