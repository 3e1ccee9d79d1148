"""The designed joint motion swum freely (swimlib.synthetic.simulated): the trial follows one integration exactly."""
import numpy as np
import pytest

from swimlib.synthetic import motion, simulated
from swimlib.synthetic.generator import Subject, simulated_truth_arrays


@pytest.fixture(scope="module")
def swum():
    subj = Subject()
    # a short trial: one warm-up cycle, 0.5 s of frames from 0.3 s before a left-hand entry (2 cycles, ~5 s)
    return subj, simulated.swim(subj.system, motion.CrawlDesign(), 0.5, 0.3, -5.5, warmup_cycles=1)


def test_frames_are_the_simulator_steps(swum):
    _, res = swum
    assert res["steps_per_cycle"] == 239 and res["q"].shape == (50, 16, 7)
    np.testing.assert_allclose(np.diff(res["time_s"]), 0.01, atol=1e-12)


def test_posed_bodies_are_the_simulated_bodies(swum):
    """Pelvis pose + spline joint angles, posed by the generator's forward kinematics, give the simulated COMs."""
    subj, res = swum
    assert simulated.posing_error(subj.system, res) < 1e-9


def test_whole_body_balance_from_the_truth_arrays(swum):
    """sum_i m_i a_i = sum_i F_fluid,i + M g frame by frame from the arrays the ground truth stores (simulated
    accelerations, not re-differentiated), to 1e-6 of the body weight; the inverse dynamics' base residual too."""
    _, res = swum
    truth = simulated_truth_arrays(res)
    m = res["tree"].mass
    weight = m.sum() * 9.81
    balance = (m[None, :, None] * truth["qdd"][..., :3]).sum(axis=1) - truth["fluid_force_N"].sum(axis=1)
    balance[:, 2] += weight
    assert np.abs(balance).max() < 1e-6 * weight
    assert np.abs(res["residual_force_global_N"]).max() < 1e-6 * weight
    parts = sum(truth[f"fluid_force_{c}_N"] for c in ("normal", "tangential", "added_mass", "buoyancy"))
    np.testing.assert_allclose(parts, truth["fluid_force_N"], atol=1e-9)


def test_trial_heads_along_plus_y_from_the_start_point(swum):
    _, res = swum
    r = res["r_base"]
    assert r[0, 0] == pytest.approx(0.0, abs=1e-12) and r[0, 1] == pytest.approx(-5.5, abs=1e-12)
    travel = r[-1] - r[0]
    assert abs(travel[0]) < 1e-9 and travel[1] > 0


def test_warmup_must_cover_the_lead():
    subj = Subject()
    with pytest.raises(ValueError, match="warmup_cycles"):
        simulated.swim(subj.system, motion.CrawlDesign(), 0.5, 0.3, -5.5, warmup_cycles=0)


def test_swum_crawl_mapping_reproduces_swum_rotations():
    """SWUM's standard crawl on the LHBM: the axis maps are rotations, and for the 3-DOF joints the LHBM angles give
    back the relative rotation of the two SWUM segments exactly (A_prox^T A_dist, in the LHBM axes)."""
    from swimlib.multibody import euler
    from swimlib.synthetic import swum_crawl
    for axes in swum_crawl.AXES.values():
        np.testing.assert_allclose(axes.T @ axes, np.eye(3), atol=1e-15)
        assert np.linalg.det(axes) == pytest.approx(1.0)
    subj = Subject()
    table = swum_crawl.joint_angles_table(subj.system)
    _, _, _, tree = swum_crawl._swum()
    A = {b: tree.R[:, tree.names.index(s)] @ swum_crawl._axes(b) for b, s in swum_crawl.SWUM_SEGMENT.items()}
    for joint in subj.system.joints:
        if len(joint.sequence) == 3:
            R_rel = np.swapaxes(A[joint.proximal], -1, -2) @ A[joint.distal]
            np.testing.assert_allclose(euler.relative_rotation_from_angles(joint.sequence, table[joint.name]), R_rel,
                                       atol=1e-9, err_msg=joint.name)
    # SWUM's zero pose is arms raised: the arm maps are the trunk map turned 180 deg about the lateral axis
    flex = euler.elementary_rotation("z", np.pi)
    np.testing.assert_allclose(swum_crawl.AXES["trunk"] @ flex, swum_crawl.AXES["arm"], atol=1e-12)


def test_arm_warp_passes_the_knots_and_increases():
    from swimlib.synthetic import swum_crawl
    knots = [[0.18, 2.32], [0.78, 2.92], [1.16, 3.61]]
    warp = swum_crawl.arm_warp(knots, 2.39)
    for x, y in knots:
        assert warp(np.array([x]))[0] == pytest.approx(y, abs=1e-12)
        assert warp(np.array([x + 2.39]))[0] == pytest.approx(y + 2.39, abs=1e-12)
    grid = np.linspace(-3.0, 6.0, 5001)
    assert np.all(np.diff(warp(grid)) > 0)
    with pytest.raises(ValueError, match="increase"):
        swum_crawl.arm_warp([[0.1, 1.0], [0.5, 0.9]], 2.39)


def test_arm_warp_stays_monotone_where_a_c2_spline_overshoots():
    """Strongly uneven knots (a slow insweep, then a fast upsweep): the periodic C2 spline through them nearly
    stops (its rate falls to 5 % of real time), the PCHIP warp passes them, increases, and is C1 across the knots and
    the cycle boundary."""
    from scipy.interpolate import CubicSpline
    from swimlib.synthetic import swum_crawl
    T = 2.39
    knots = [[0.0, 0.0], [1.01, 0.563], [1.37, 1.2117], [1.73, 1.3576], [1.95, 1.8132]]
    x = np.array([k[0] for k in knots] + [T])
    y = np.array([k[1] for k in knots] + [T])
    assert 1.0 + CubicSpline(x, y - x, bc_type="periodic")(np.linspace(0, T, 4001), 1).min() < 0.06   # C2 stalls
    warp = swum_crawl.arm_warp(knots, T)
    grid = np.linspace(-T, 2 * T, 20001)
    w = warp(grid)
    assert np.all(np.diff(w) > 0)
    for xk, yk in knots:
        assert warp(np.array([xk + T]))[0] == pytest.approx(yk + T, abs=1e-12)
    eps = 1e-7                                                     # C1: the rate is the same on both sides
    for xk in [k[0] + c for k in knots for c in (0.0, T)]:
        at = warp(np.array([xk - eps, xk, xk + eps]))
        assert (at[1] - at[0]) / eps == pytest.approx((at[2] - at[1]) / eps, abs=1e-4)


def test_symmetric_arm_knots_put_the_right_arm_half_a_cycle_later():
    from swimlib.synthetic import generator, swum_crawl
    T = 2.39
    knots = generator.symmetric_arm_knots(generator.START_ARM_KNOTS, T)
    left, right = (swum_crawl.arm_warp(knots[s], T) for s in ("left", "right"))
    tau = np.linspace(0.0, 2 * T, 997)
    lag = right(tau + T / 2) - left(tau) - T / 2               # SWUM's time is periodic: whole cycles are the same
    np.testing.assert_allclose(lag, T * np.round(lag / T), atol=1e-12)


def test_tuning_changes_only_what_it_names():
    """Each Tuning field against the untuned crawl: kick gain about the leg means, legs ahead by the lead, elbow
    flexion scaled at the middle of the pull window and untouched outside it, hip flexion offset, the gliding
    shoulder lowered only in its window, the lumbar twist on the third lumbar angle; everything else unchanged."""
    from swimlib.synthetic import swum_crawl
    subj = Subject()
    T = 2.39
    tau = np.append(np.linspace(0.0, T, 240, endpoint=False), [1.45, 0.45])    # + the windows' middles
    base = swum_crawl.angles_function(subj.system, T)(tau)
    tune = swum_crawl.Tuning(kick_lead_s=0.35, elbow_gain=0.5, elbow_window_s=(0.8, 2.1), hip_flexion_deg=10.0,
                             glide_shoulder_deg=12.0, glide_window_s=(-0.15, 1.05), twist_gain=1.0)
    tuned = swum_crawl.angles_function(subj.system, T, tuning=tune)(tau)
    led = swum_crawl.angles_function(subj.system, T)(tau + 0.35)
    np.testing.assert_allclose(tuned["right_knee"], led["right_knee"], atol=1e-12)
    np.testing.assert_allclose(tuned["left_hip"], led["left_hip"] + np.radians([10.0, 0, 0]), atol=1e-12)
    mid = -2                                                         # left pull window's middle: gain reached
    assert tuned["left_elbow"][mid, 0] == pytest.approx(0.5 * base["left_elbow"][mid, 0], abs=1e-12)
    outside = (tau > 0.1) & (tau < 0.75)                             # left elbow outside its window
    np.testing.assert_allclose(tuned["left_elbow"][outside], base["left_elbow"][outside], atol=1e-12)
    np.testing.assert_allclose(tuned["left_elbow"][:, 1], base["left_elbow"][:, 1], atol=1e-12)
    glide = -1                                                       # left glide window's middle
    assert base["left_shoulder"][glide, 0] - tuned["left_shoulder"][glide, 0] == pytest.approx(np.radians(12.0))
    late = (tau > 1.1) & (tau < 1.0 + T / 2 - 0.2)                   # after the left glide, before the right one
    np.testing.assert_allclose(tuned["left_shoulder"][late], base["left_shoulder"][late], atol=1e-12)
    twist = np.radians(swum_crawl.TWIST_AMPLITUDE_DEG) * np.cos(2 * np.pi * (tau / T - swum_crawl.TWIST_PEAK_PHASE))
    np.testing.assert_allclose(tuned["lumbar"][:, 2] - base["lumbar"][:, 2], twist, atol=1e-12)
    for name in ("cervical", "atlanto_occipital", "right_wrist"):
        np.testing.assert_allclose(tuned[name], base[name], atol=1e-12)
    with pytest.raises(ValueError, match="unknown tuning keys"):
        swum_crawl.Tuning.from_dict({"kick_gain": 1.2, "neck_gain": 1.0})


def test_swum_crawl_trial_poses_are_the_simulated_bodies():
    """Another joint motion (SWUM's crawl on the LHBM): the truth's angles are the knot spline the simulator
    integrated, so posing them gives the simulated COMs."""
    subj = Subject()
    res = simulated.swim(subj.system, motion.CrawlDesign(), 0.3, 0.3, -5.5, warmup_cycles=1,
                         angles_of_tau=simulated.swum_crawl_angles(subj.system))
    assert simulated.posing_error(subj.system, res) < 1e-9


def test_the_generator_regenerates_the_embedded_default_trial(tmp_path):
    """`python -m swimlib.synthetic` (the free swim, about 20 s) gives the embedded default trial back from its seed:
    the trial files as written, the ground truth and the recorded recipe to 1e-9 of each array's scale (the same
    machine gives them bit for bit; another one's floating-point paths may move the last bits)."""
    import json

    from swimlib.io import read_trial
    from swimlib.synthetic.generator import DEFAULT_DIR, DEFAULT_SEED, generate

    generate(seed=DEFAULT_SEED, out_dir=tmp_path, free_swimming=True)
    for name in ("static.tsv", "static.c3d", "dynamic.tsv", "dynamic.c3d"):
        saved, again = read_trial(DEFAULT_DIR / name), read_trial(tmp_path / name)
        assert saved.labels == again.labels, name
        np.testing.assert_allclose(again.positions, saved.positions, atol=2e-6, equal_nan=True, err_msg=name)
    saved, again = np.load(DEFAULT_DIR / "ground_truth.npz"), np.load(tmp_path / "ground_truth.npz")
    assert saved.files == again.files
    for key in saved.files:
        if saved[key].dtype.kind == "f":
            scale = max(1.0, float(np.nanmax(np.abs(saved[key]), initial=0.0)))
            np.testing.assert_allclose(again[key], saved[key], rtol=0, atol=1e-9 * scale, equal_nan=True, err_msg=key)
        else:
            np.testing.assert_array_equal(again[key], saved[key], err_msg=key)

    def numbers(value, path="subject.json"):
        if isinstance(value, dict):
            return [x for k in sorted(value) for x in numbers(value[k], f"{path}/{k}")]
        if isinstance(value, list):
            return [x for k, v in enumerate(value) for x in numbers(v, f"{path}/{k}")]
        return [(path, value)]

    recorded = numbers(json.loads((DEFAULT_DIR / "subject.json").read_text()))
    regenerated = numbers(json.loads((tmp_path / "subject.json").read_text()))
    assert [p for p, _ in recorded] == [p for p, _ in regenerated]
    for (path, a), (_, b) in zip(recorded, regenerated):
        if isinstance(a, float):
            assert b == pytest.approx(a, rel=1e-9, abs=1e-12), path
        else:
            assert a == b, path
