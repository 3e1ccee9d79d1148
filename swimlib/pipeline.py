"""The whole chain as plain functions: what the notebooks and batch runs both call.

Stages exchange results only through files in ``run_dir`` (``swimlib/README.md`` "Data flow"):

1. :func:`process_markers` -> ``markers_processed.npz``, ``model.json``, ``calibration.json``, ``processing.json``
2. :func:`analyse_kinematics` -> ``kinematics.npz``, ``kinematics.csv``, ``events.csv``, ``kinematics_summary.json``
3. :func:`compute_hydrodynamics` -> ``hydrodynamics.npz``, ``fluid_forces.csv``, ``hydrodynamics_summary.json``
4. :func:`compute_inverse_dynamics` -> ``inverse_dynamics.npz``, ``joint_loads.csv``, ``summary.json``

Each stage writes a manifest last (``manifest_<stage>.json``: the configuration keys it read, the hashes of its input
and output files, the swimlib version; ``swimlib/README.md`` "Run folders and manifests"). :func:`ensure` reruns
the first stage whose manifest is missing or does not match and every stage after it, so a notebook can run alone
and never reads stale results. :func:`run` runs all four into a temporary folder and moves it into place only when
every stage succeeded (:mod:`swimlib.runfolder`).
"""
from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import logging
import shutil
import time
from pathlib import Path

import numpy as np

from swimlib import __version__, analysis, background, io, runfolder
from swimlib import model as lhbm
from swimlib.config import resolve
from swimlib.errors import ConfigError, SwimlibError
from swimlib.paths import runs_dir
from swimlib.multibody import System, euler, kinematics

# swimlib.markers is imported by the functions of stage 1 and 2 that use it: `simulate`, which takes only the
# result-file writers from here, does not need it.

#: seconds of measured motion kept on each side of the analysed cycle for the splines (no end effects)
SPLINE_MARGIN_S = 0.25
STAGES = ("markers", "kinematics", "hydrodynamics", "inverse_dynamics")
log = logging.getLogger(__name__)


# --------------------------------------------------------------------------- small file helpers
def _write_json(path: Path, data) -> None:
    path.write_text(json.dumps(data, indent=1, sort_keys=True, default=_json_default))


def _json_default(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def read_json(path):
    return json.loads(Path(path).read_text())


def write_csv(path: Path, columns: dict, digits: int = 6) -> None:
    """Columns of equal length as CSV (header = the dict keys, units in the names)."""
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    np.savetxt(path, data, delimiter=",", header=",".join(names), comments="", fmt=f"%.{digits}g")


def read_csv(path) -> dict:
    path = Path(path)
    with path.open() as handle:
        names = handle.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, k] for k, name in enumerate(names)}


def subject_of(cfg: dict) -> dict:
    return {"mass_kg": cfg["mass"], "height_m": cfg["height"], "sex": cfg["sex"]}


def hand_point(trial_markers: dict, side: str) -> np.ndarray:
    """Hand point used for the stroke events: midpoint of the 2nd and 5th metacarpal-head markers."""
    s = side[0].upper()
    return 0.5 * (trial_markers[f"{s}LH"] + trial_markers[f"{s}MH"])


def foot_point(trial_markers: dict, side: str) -> np.ndarray:
    """Foot point used for the kick events: midpoint of the 1st and 5th metatarsal-head markers."""
    s = side[0].upper()
    return 0.5 * (trial_markers[f"{s}FM1"] + trial_markers[f"{s}FM5"])


def _interp_nan(time_s, values):
    """Linear interpolation across NaNs (only for locating the cycle before gap filling)."""
    out = np.array(values, dtype=float)
    for k in range(out.shape[1]):
        good = np.isfinite(out[:, k])
        if good.sum() >= 2:
            out[~good, k] = np.interp(time_s[~good], time_s[good], out[good, k])
    return out


# --------------------------------------------------------------------------- stage 1: markers and model
def _read(cfg: dict, key: str):
    path = cfg[key]
    if not path:
        raise ConfigError(f"configuration key '{key}' (the {key} trial file) is not set")
    return io.read_trial(path, mapping=cfg.get("mapping"))


def find_cycle(cfg: dict, trial) -> analysis.Cycle:
    """The analysed cycle: ``cycle_start``/``cycle_end`` if given, else the first complete left-hand cycle."""
    t = trial.time_s
    if cfg["cycle_start"] is not None:
        start, end = cfg["cycle_start"], cfg["cycle_end"]
        if start < t[0] or end > t[-1]:
            raise ConfigError(f"cycle {start}-{end} s lies outside the dynamic trial {trial.source} "
                              f"({t[0]:.3f}-{t[-1]:.3f} s)")
        return analysis.Cycle(start, end, "configuration")
    hand = _interp_nan(t, hand_point(trial.markers(["LLH", "LMH"]), "left"))
    return analysis.detect_cycle(t, hand[:, 2])


def process_markers(cfg: dict, run_dir, out_dir=None, tasks=None) -> dict:
    """Stage 1: read both trials, fill gaps, low-pass filter, calibrate the static trial, build the LHBM.

    Writes into ``out_dir`` (default ``run_dir``; stage 1 reads nothing from the run folder). With ``tasks`` (a
    :class:`swimlib.background.Tasks`) Winter's residual curves, which no later stage reads, are computed there: the
    result's ``"background"`` maps ``residual_analysis.npz`` to its task, which the caller waits for."""
    from swimlib import markers
    from swimlib.markers import plausibility

    run_dir = Path(out_dir or run_dir)
    subject = subject_of(cfg)
    static, dynamic = _read(cfg, "static"), _read(cfg, "dynamic")
    io.require(static)
    io.require(dynamic)
    # strict=False: a static marker lost at the start or end is fine; calibrate averages the complete frames
    static_proc, static_report = markers.process_trial(static, max_gap=cfg["max_gap"], cutoff=cfg["cutoff"],
                                                       strict=False)
    calib = markers.calibrate_details(static_proc, subject)
    plausibility.check_trials(static, dynamic, calib, subject, cfg)    # before anything is written
    system = lhbm.build_lhbm(subject, calib.geometry)

    cycle = find_cycle(cfg, dynamic)
    t = dynamic.time_s
    window_s = (max(t[0], cycle.start_s - SPLINE_MARGIN_S), min(t[-1], cycle.end_s + SPLINE_MARGIN_S))
    dyn_proc, dyn_report = markers.process_trial(dynamic, max_gap=cfg["max_gap"], cutoff=cfg["cutoff"],
                                                 window_s=window_s)
    system.save(run_dir / "model.json")
    np.savez(run_dir / "markers_processed.npz", labels=np.array(dyn_proc.labels),
                        positions=dyn_proc.positions, raw_positions=dynamic.positions, time_s=dyn_proc.time_s,
                        rate_hz=dyn_proc.rate_hz, window_s=np.array(window_s),
                        static_labels=np.array(static_proc.labels), static_positions=static_proc.positions)
    residual = (run_dir / "residual_analysis.npz", dynamic, dyn_report)
    if tasks is None:
        save_residual_analysis(*residual)
        pending = {}
    else:
        pending = {residual[0].name: tasks.submit(save_residual_analysis, *residual)}
        log.debug("%s: the residual analysis runs %s", run_dir,
                  "in a background process" if pending[residual[0].name].forked else "in line")
    _write_json(run_dir / "calibration.json", {"geometry": calib.geometry, "parameters": calib.parameters,
                                                "static_frames_used": int(len(calib.used_frames)),
                                                "subject": subject})
    processing = {"cycle": {"start_s": cycle.start_s, "end_s": cycle.end_s, "source": cycle.source},
                  "window_s": list(window_s), "dynamic": _report_summary(dyn_report),
                  "static": _report_summary(static_report), "dynamic_file": str(cfg["dynamic"]),
                  "static_file": str(cfg["static"]), "rate_hz": dyn_proc.rate_hz}
    _write_json(run_dir / "processing.json", processing)
    return {"system": system, "calibration": calib, "cycle": cycle, "dynamic": dyn_proc, "report": dyn_report,
            "background": pending}


def save_residual_analysis(path, trial, report: dict) -> Path:
    """Winter's residual curves of every marker of the dynamic trial (Winter 2009, 3.4.4.3), as stage 1 computed them.

    With a fixed configured cut-off the analysis is run here for information on the markers inside the processed
    window (the filter used the configured value). Arrays, one row per marker in ``labels``: ``cutoffs_hz``,
    ``residuals`` and ``fitted_line`` (m), ``intercept``, ``slope``, ``fit_range_hz`` (lo, hi), ``cutoff_hz``
    (Winter's choice), ``chosen`` (whether the filter used it).
    """
    from swimlib.markers.filtering import winter_per_marker

    rows = {name: (result, True) for name, result in report["winter"].items() if result is not None}
    todo = [name for name, result in report["winter"].items() if result is None]
    if todo:           # for information, with the same analysis the filter would have run (all markers at once)
        results = winter_per_marker(np.stack([trial.marker(n) for n in todo], axis=1), trial.rate_hz,
                                    window=report["window"])
        rows.update({n: (r, False) for n, r in zip(todo, results)
                     if r is not None and np.all(np.isfinite(r["residuals"]))})
    names = sorted(rows)
    pick = lambda key: np.array([rows[n][0][key] for n in names], dtype=float)  # noqa: E731
    path = Path(path)
    np.savez(path, labels=np.array(names, dtype=str), cutoffs_hz=pick("cutoffs_hz"), residuals=pick("residuals"),
             fitted_line=pick("fitted_line"), intercept=pick("intercept"), slope=pick("slope"),
             fit_range_hz=pick("fit_range_hz"), cutoff_hz=pick("cutoff_hz"),
             chosen=np.array([rows[n][1] for n in names], dtype=bool))
    return path


def load_residual_analysis(run_dir, marker: str) -> dict:
    """One marker's residual analysis from ``residual_analysis.npz`` (keys of
    :func:`swimlib.markers.winter_cutoff`, plus ``chosen``: whether the filter used Winter's cut-off)."""
    with np.load(Path(run_dir) / "residual_analysis.npz") as data:
        labels = [str(x) for x in data["labels"]]
        if marker not in labels:
            raise KeyError(f"residual_analysis.npz has no residual curve for marker {marker!r}; it has {labels}")
        k = labels.index(marker)
        out = {key: data[key][k] for key in data.files if key != "labels"}
    for key in ("intercept", "slope", "cutoff_hz"):
        out[key] = float(out[key])
    out["fit_range_hz"] = tuple(float(x) for x in out["fit_range_hz"])
    out["chosen"] = bool(out["chosen"])
    return out


def _report_summary(report: dict) -> dict:
    return {"gaps": report["gaps"], "cutoff_hz": report["cutoff_hz"],
            "effective_cutoff_hz": report.get("effective_cutoff_hz")}


def load_processed(run_dir):
    """The processed dynamic trial as ``(time_s, {label: (n, 3)}, rate_hz)`` from ``markers_processed.npz``."""
    with np.load(Path(run_dir) / "markers_processed.npz") as data:
        labels = [str(x) for x in data["labels"]]
        positions, time_s, rate = data["positions"], data["time_s"], float(data["rate_hz"])
    return time_s, {name: positions[:, k] for k, name in enumerate(labels)}, rate


# --------------------------------------------------------------------------- stage 2: kinematics
def measured_motion(system: System, calibration: dict, time_s, trial_markers: dict, frames_slice: slice):
    """Driver angles and pelvis pose from the measured ISB segment frames (the inputs of the kinematic analysis).

    Returns ``(Motion, frames)`` where ``frames`` are the measured segment frames ``{body: (origin, R)}``.
    """
    from swimlib import markers

    sel = {name: values[frames_slice] for name, values in trial_markers.items()}
    jc = markers.joint_centres(sel, calibration["parameters"])
    frames = markers.segment_frames(sel, jc)
    A = np.stack([frames[name][1] for name in system.body_names], axis=1)
    origin, R = frames["pelvis"]
    com_from_origin = lhbm.body_parameters(system.subject, calibration["geometry"])["pelvis"].com_local
    r_base = origin + R @ com_from_origin
    p_base = euler.from_matrix(R)
    angles = kinematics.measured_joint_angles(system, A)
    return kinematics.Motion(np.asarray(time_s)[frames_slice], r_base, p_base, angles), frames


def run_motion(run_dir, system: System | None = None):
    """``(Motion, frames)`` of a run folder after stage 1: the measured driver angles and pelvis pose over the
    spline window (the cycle plus margins) — what stage 2 analyses, e.g. to rerun it with the thesis driver."""
    run_dir = Path(run_dir)
    system = system or System.load(run_dir / "model.json")
    processing = read_json(run_dir / "processing.json")
    time_s, mk, _ = load_processed(run_dir)
    w0, w1 = processing["window_s"]
    window = slice(int(np.searchsorted(time_s, w0 - 1e-9)), int(np.searchsorted(time_s, w1 + 1e-9)))
    return measured_motion(system, read_json(run_dir / "calibration.json"), time_s, mk, window)


def rotations(system: System, q) -> dict:
    """{body: (n, 3, 3)} body-to-global rotation matrices from ``q`` (n, 16, 7)."""
    return {name: euler.rotation_matrix(q[:, k, 3:]) for k, name in enumerate(system.body_names)}


def analyse_kinematics(cfg: dict, run_dir, out_dir=None) -> dict:
    """Stage 2: consistent LHBM kinematics over the analysed cycle, joint angles, body roll, stroke events.

    Reads stage 1's files in ``run_dir``, writes into ``out_dir`` (default ``run_dir``)."""
    run_dir = Path(run_dir)
    out_dir = Path(out_dir or run_dir)
    system = System.load(run_dir / "model.json")
    processing = read_json(run_dir / "processing.json")
    time_s, mk, _ = load_processed(run_dir)
    start, end = processing["cycle"]["start_s"], processing["cycle"]["end_s"]
    w0, w1 = processing["window_s"]
    window = slice(int(np.searchsorted(time_s, w0 - 1e-9)), int(np.searchsorted(time_s, w1 + 1e-9)))
    motion, frames = measured_motion(system, read_json(run_dir / "calibration.json"), time_s, mk, window)
    analysis.check_swimming_frame(frames["pelvis"][1], source=processing["dynamic_file"])
    times = np.linspace(start, end, cfg["frames"])
    kin = kinematics.kinematic_analysis(system, motion, times, driver=cfg["driver"])
    pct = analysis.cycle_pct(times, start, end)

    rot = rotations(system, kin.q)
    angles = analysis.lower_limb_angles(rot)
    at = lambda name: np.column_stack([np.interp(times, time_s, mk[name][:, k]) for k in range(3)])  # noqa: E731
    shoulder_roll = analysis.shoulder_roll(at("RAC"), at("LAC"))
    hip_roll = analysis.hip_roll(at("RASIS"), at("LASIS"))

    cycle = analysis.Cycle(start, end, processing["cycle"]["source"])
    events = analysis.stroke_events(time_s, hand_point(mk, "left"), hand_point(mk, "right"), foot_point(mk, "left"),
                                    foot_point(mk, "right"), cycle=cycle, midline=0.5 * (mk["RASIS"] + mk["LASIS"]))
    table = analysis.events_table(events)
    beats = analysis.six_beat_check(events)
    analysis.write_table_csv(table, out_dir / "events.csv")

    np.savez(out_dir / "kinematics.npz", **kin.arrays(), cycle_pct=pct, body_names=np.array(
        system.body_names), driver=kin.driver, iterations=kin.iterations,
        **{f"angle_{k}": v for k, v in angles.items()}, shoulder_roll_deg=shoulder_roll, hip_roll_deg=hip_roll,
        **{f"driver_{name}_rad": v[0] for name, v in kin.joint_angles.items()})
    columns = {"time_s": times, "cycle_pct": pct}
    for name in ("hip_flexion", "knee_flexion", "ankle_flexion"):
        for side in ("right", "left"):
            columns[f"{name}_{side}_deg"] = angles[f"{name}_{side}_deg"]
    columns["shoulder_roll_deg"] = shoulder_roll
    columns["hip_roll_deg"] = hip_roll
    write_csv(out_dir / "kinematics.csv", columns)

    summary = {
        "cycle": {"start_s": start, "end_s": end, "duration_s": end - start, "source": cycle.source,
                  "frames": int(cfg["frames"])},
        "max_constraint_residual": float(kin.residual_max.max()),
        "newton_raphson_iterations_max": int(kin.iterations.max()),
        "angle_ranges_deg": {k: float(np.ptp(v)) for k, v in columns.items() if k.endswith("_deg")},
        "roll_deg": {"shoulder_min": float(shoulder_roll.min()), "shoulder_max": float(shoulder_roll.max()),
                     "hip_min": float(hip_roll.min()), "hip_max": float(hip_roll.max())},
        "six_beat": beats,
        "events": table,
        "phases": [list(row) for row in events["phases"]],
    }
    _write_json(out_dir / "kinematics_summary.json", summary)
    return {"system": system, "kinematics": kin, "motion": motion, "angles": angles, "events": events,
            "summary": summary}


def load_kinematics(run_dir):
    """``kinematics.npz`` as a dict of arrays."""
    with np.load(Path(run_dir) / "kinematics.npz") as data:
        return {k: data[k] for k in data.files}


# --------------------------------------------------------------------------- stage 3: hydrodynamic forces
def compute_hydrodynamics(cfg: dict, run_dir, out_dir=None) -> dict:
    """Stage 3: the configured fluid model (:mod:`swimlib.fluid`; default SWUM on the 21 cones placed on the LHBM)
    driven by the consistent kinematics.

    Writes ``hydrodynamics.npz`` (per body and component, plus the model's own arrays), ``fluid_forces.csv``
    (``swimlib/README.md`` "Result files"), ``hydrodynamics_summary.json`` and the model's own files (SWUM: the
    Swumsuit input files of the same motion in ``swumsuit_inputs/``, for owners of Swumsuit) into ``out_dir``.
    """
    from swimlib import fluid
    from swimlib.swum.forces import write_fluid_forces_csv

    run_dir = Path(run_dir)
    out_dir = Path(out_dir or run_dir)
    system = System.load(run_dir / "model.json")
    kin = load_kinematics(run_dir)
    t0 = time.perf_counter()
    result = fluid.compute(cfg, system, kin)
    engine_s = time.perf_counter() - t0
    np.savez(out_dir / "hydrodynamics.npz", **result.npz_arrays(kin["time_s"]))
    write_fluid_forces_csv(out_dir / "fluid_forces.csv", kin["time_s"], result, cycle_pct=kin["cycle_pct"])
    fluid.write(result, cfg, kin, out_dir)
    names = system.body_names
    force = result.force_global
    magnitude = {c: np.linalg.norm(f, axis=-1).sum(axis=1) for c, (f, _) in result.components.items()}
    total = sum(np.mean(m) for m in magnitude.values())
    summary = {
        "fluid_model": result.model,
        "components": list(result.component_names),
        "peak_fluid_force_N": {name: {axis: float(np.abs(force[:, k, a]).max()) for a, axis in enumerate("XYZ")}
                               for k, name in enumerate(names)},
        "right_lower_limb_peak_Z_N": {b: float(force[:, names.index(b), 2].max())
                                      for b in ("right_foot", "right_leg", "right_thigh")},
        "component_share_pct": {c: float(100 * np.mean(m) / total) for c, m in magnitude.items()},
        "forward_force_mean_N": float(force[:, :, 1].sum(axis=1).mean()),
        "engine_s": engine_s,
    }
    if isinstance(result.details, dict) and "n_plates_total" in result.details:
        summary["n_plates_total"] = result.details["n_plates_total"]
    _write_json(out_dir / "hydrodynamics_summary.json", summary)
    out = {"result": result, "summary": summary}
    if isinstance(result.details, dict):
        out.update(plates=result.details.get("plates"), forces=result.details.get("forces"))
    return out


# --------------------------------------------------------------------------- stage 4: inverse dynamics
LOWER_LIMB = ("hip", "knee", "ankle")


def joint_load_columns(system: System, loads, time_s, pct) -> dict:
    """The ``joint_loads.csv`` columns (``swimlib/README.md`` "Result files").

    ``<joint>_<side>_force_N`` = magnitude of the intersegmental force; ``<joint>_<side>_torque_Nm`` = -M_zeta with M
    the net moment of the proximal on the distal body at the joint centre in the proximal frame (thesis Fig. 7-2
    convention: hip extension +, knee flexion +, ankle plantarflexion +); pelvis residuals (global, about its COM).
    """
    names = [j.name for j in system.joints]
    columns = {"time_s": time_s, "cycle_pct": pct}
    for joint in LOWER_LIMB:
        for side in ("right", "left"):
            k = names.index(f"{side}_{joint}")
            columns[f"{joint}_{side}_force_N"] = np.linalg.norm(loads.force_global[:, k], axis=1)
            columns[f"{joint}_{side}_torque_Nm"] = -loads.moment_proximal[:, k, 2]
    for a, axis in enumerate("XYZ"):
        columns[f"residual_F{axis}_N"] = loads.residual_force_global[:, a]
    for a, axis in enumerate("XYZ"):
        columns[f"residual_M{axis}_Nm"] = loads.residual_moment_global[:, a]
    return columns


def pinocchio_difference(system: System, kin, force_global, moment_local, loads) -> dict | None:
    """Largest differences between our joint loads and Pinocchio's RNEA on the same motion and forces."""
    try:
        from swimlib.multibody import oracle
    except ImportError:  # pin is a test dependency: the check is skipped without it
        return None
    ref = oracle.pinocchio_joint_loads(system, kin, force_global, moment_local)
    return {"force_N": float(np.abs(ref["force_global"] - loads.force_global).max()),
            "moment_Nm": float(np.abs(ref["moment_proximal"] - loads.moment_proximal).max()),
            "residual_force_N": float(np.abs(ref["residual_force_global"] - loads.residual_force_global).max()),
            "residual_moment_Nm": float(np.abs(ref["residual_moment_global"] - loads.residual_moment_global).max())}


def compute_inverse_dynamics(cfg: dict, run_dir, out_dir=None) -> dict:
    """Stage 4: Eq. (4-25) with gravity + fluid forces; joint loads, pelvis residuals, ``summary.json``.

    Reads stages 1-3's files in ``run_dir``, writes into ``out_dir`` (default ``run_dir``)."""
    from swimlib.multibody.dynamics import inverse_dynamics

    run_dir = Path(run_dir)
    out_dir = Path(out_dir or run_dir)
    system = System.load(run_dir / "model.json")
    kin = load_kinematics(run_dir)
    with np.load(run_dir / "hydrodynamics.npz") as hydro:
        force_global, moment_local = hydro["force_global_N"], hydro["moment_local_Nm"]
    state = kinematics.KinematicsResult(kin["time_s"], kin["q"], kin["qd"], kin["qdd"], kin["residual_max"],
                                        kin["iterations"], str(kin["driver"]))
    loads = inverse_dynamics(system, state, force_global, moment_local)
    columns = joint_load_columns(system, loads, kin["time_s"], kin["cycle_pct"])
    write_csv(out_dir / "joint_loads.csv", columns)
    np.savez(out_dir / "inverse_dynamics.npz", time_s=kin["time_s"], lam=loads.lam,
                        joint_names=np.array(loads.joint_names), force_global_N=loads.force_global,
                        moment_proximal_Nm=loads.moment_proximal,
                        residual_force_global_N=loads.residual_force_global,
                        residual_moment_global_Nm=loads.residual_moment_global,
                        **{f"driver_torque_{k}_Nm": v for k, v in loads.driver_torque.items()})
    kin_summary = read_json(run_dir / "kinematics_summary.json")
    hydro_summary = read_json(run_dir / "hydrodynamics_summary.json")
    weight = system.total_mass * float(np.linalg.norm(system.gravity))
    residual_force = np.linalg.norm(loads.residual_force_global, axis=1)
    phases = [tuple(p) for p in kin_summary["phases"]]
    summary = {
        "cycle": kin_summary["cycle"],
        "max_constraint_residual": kin_summary["max_constraint_residual"],
        "angle_ranges_deg": kin_summary["angle_ranges_deg"],
        "roll_deg": kin_summary["roll_deg"],
        "six_beat": kin_summary["six_beat"]["six_beat"],
        "peak_fluid_force_N": hydro_summary["peak_fluid_force_N"],
        "fluid_component_share_pct": hydro_summary["component_share_pct"],
        "table7_1": analysis.peak_table(columns),
        "residual_peaks": {"force_N": float(residual_force.max()),
                           "force_pct_body_weight": float(100 * residual_force.max() / weight),
                           "moment_Nm": float(np.linalg.norm(loads.residual_moment_global, axis=1).max())},
        "phase_budget": {name: analysis.phase_summary(kin["time_s"], columns[name], phases)
                         for name in columns if name.endswith(("_force_N", "_torque_Nm"))
                         and not name.startswith("residual")},
        "pinocchio_max_difference": pinocchio_difference(system, state, force_global, moment_local, loads),
        "body_weight_N": weight,
    }
    _write_json(out_dir / "summary.json", summary)
    return {"system": system, "loads": loads, "columns": columns, "summary": summary}


# --------------------------------------------------------------------------- manifests and running everything
STAGE_FUNCTIONS = {"markers": process_markers, "kinematics": analyse_kinematics,
                   "hydrodynamics": compute_hydrodynamics, "inverse_dynamics": compute_inverse_dynamics}

#: configuration keys each stage reads (hashed into its manifest); stage 3 adds its fluid model's keys
STAGE_KEYS = {
    "markers": ("static", "dynamic", "mapping", "mass", "height", "sex", "cycle_start", "cycle_end", "max_gap",
                "cutoff", "check_height_tol", "check_static_pose", "check_max_speed", "check_length_jump"),
    "kinematics": ("frames", "driver"),
    "hydrodynamics": ("fluid_model",),
    "inverse_dynamics": (),
}
#: files of earlier stages each stage reads (hashed into its manifest)
STAGE_INPUTS = {
    "markers": (),
    "kinematics": ("model.json", "processing.json", "calibration.json", "markers_processed.npz"),
    "hydrodynamics": ("model.json", "kinematics.npz"),
    "inverse_dynamics": ("model.json", "kinematics.npz", "kinematics_summary.json", "hydrodynamics.npz",
                         "hydrodynamics_summary.json"),
}
#: configuration keys naming input files outside the run folder (the trials), hashed by content
TRIAL_KEYS = ("static", "dynamic", "mapping")
MANIFEST_VERSION = 1


def manifest_name(stage: str) -> str:
    return f"manifest_{stage}.json"


@functools.lru_cache(maxsize=1)
def code_digest() -> str:
    """SHA-256 of swimlib's own Python files (names and contents): results of edited code are never reused."""
    package = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        h.update(path.relative_to(package).as_posix().encode() + b"\0" + path.read_bytes())
    return h.hexdigest()


def stage_keys(stage: str, cfg: dict) -> tuple:
    keys = STAGE_KEYS[stage]
    if stage == "hydrodynamics":
        from swimlib import fluid
        keys = keys + fluid.get(cfg["fluid_model"]).keys
    return keys


def _config_part(stage: str, cfg: dict) -> dict:
    return {key: cfg[key] for key in stage_keys(stage, cfg)}


def _sha(data) -> str:
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()


def _input_digests(stage: str, cfg: dict, inputs_dir: Path) -> dict:
    out = {}
    if stage == "markers":
        for key in TRIAL_KEYS:
            if cfg.get(key):
                path = Path(cfg[key])
                out[f"{key}:{path.name}"] = runfolder.sha256(path) if path.is_file() else "missing"
    for name in STAGE_INPUTS[stage]:
        path = inputs_dir / name
        out[name] = runfolder.sha256(path) if path.exists() else "missing"
    return out


def write_manifest(stage: str, cfg: dict, inputs_dir, out_dir, outputs) -> dict:
    """Write ``manifest_<stage>.json`` into ``out_dir`` (after every other file of the stage)."""
    out_dir = Path(out_dir)
    config_part = _config_part(stage, cfg)
    manifest = {"swimlib_manifest": MANIFEST_VERSION, "stage": stage, "swimlib_version": __version__,
                "swimlib_code_sha256": code_digest(),
                "config": config_part, "config_sha256": _sha(config_part),
                "inputs_sha256": _input_digests(stage, cfg, Path(inputs_dir)),
                "outputs_sha256": {name: runfolder.sha256(out_dir / name) for name in sorted(outputs)}}
    _write_json(out_dir / manifest_name(stage), manifest)
    return manifest


def stale_reason(stage: str, cfg: dict, run_dir, inputs_dir=None) -> str | None:
    """Why ``stage``'s results in ``run_dir`` cannot be used for ``cfg`` (None: they can).

    Checks the manifest (present, a swimlib manifest of this stage and version), the hash of the configuration keys
    the stage reads, the hashes of its input files (trials; earlier stages' files in ``inputs_dir``, default
    ``run_dir``) and of its own output files.
    """
    run_dir = Path(run_dir)
    inputs_dir = Path(inputs_dir or run_dir)
    path = run_dir / manifest_name(stage)
    if not path.is_file():
        return f"{path.name} is missing (stage not run, failed or interrupted)"
    try:
        manifest = read_json(path)
        if not isinstance(manifest, dict) or manifest.get("swimlib_manifest") != MANIFEST_VERSION \
                or manifest.get("stage") != stage:
            raise ValueError
    except ValueError:
        return f"{path.name} is not a swimlib manifest of stage '{stage}'"
    if manifest.get("swimlib_version") != __version__:
        return f"{path.name} was written by swimlib {manifest.get('swimlib_version')} (this is {__version__})"
    if manifest.get("swimlib_code_sha256") != code_digest():
        return f"{path.name} was written by a different build of swimlib {__version__} (its code has changed)"
    config_part = _config_part(stage, cfg)
    if manifest.get("config_sha256") != _sha(config_part):
        old = manifest.get("config", {})
        changed = [f"{k} {old.get(k)!r} -> {v!r}" for k, v in config_part.items() if old.get(k) != v]
        return f"stage '{stage}' configuration changed ({', '.join(changed) or 'keys differ'})"
    inputs = _input_digests(stage, cfg, inputs_dir)
    if manifest.get("inputs_sha256") != inputs:
        old = manifest.get("inputs_sha256", {})
        changed = sorted(k for k in set(inputs) | set(old) if inputs.get(k) != old.get(k))
        return f"stage '{stage}' input files changed ({', '.join(changed)})"
    for name, digest in manifest.get("outputs_sha256", {}).items():
        if not (run_dir / name).exists() or runfolder.sha256(run_dir / name) != digest:
            return f"stage '{stage}' result file {name} is missing or was modified"
    return None


def _stage_outputs(work: Path) -> list:
    return sorted(p.name for p in work.iterdir())


def run_stage(stage: str, cfg: dict, run_dir) -> dict:
    """Run one stage on the files of ``run_dir`` into a temporary folder inside it, write its manifest, then move
    the files in (manifest last) and remove the files of the stage's previous run that this run did not write (e.g.
    another fluid model's). A failure leaves ``run_dir`` as it was, minus this stage's old manifest.
    """
    run_dir = Path(run_dir)
    previous = _recorded_outputs(run_dir / manifest_name(stage))
    (run_dir / manifest_name(stage)).unlink(missing_ok=True)
    work = runfolder.scratch(run_dir, f"stage-{stage}")
    try:
        out = STAGE_FUNCTIONS[stage](cfg, run_dir, work)
        outputs = _stage_outputs(work)
        write_manifest(stage, cfg, run_dir, work, outputs)
        for name in sorted(set(previous) - set(outputs)):
            runfolder.remove(run_dir / name)
        runfolder.merge(work, run_dir, outputs + [manifest_name(stage)], last=manifest_name(stage))
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise
    return out


def _recorded_outputs(manifest_path: Path) -> list:
    """The output names a (readable) manifest lists; none for a missing or foreign one."""
    try:
        outputs = read_json(manifest_path).get("outputs_sha256", {})
    except (OSError, ValueError, AttributeError):
        return []
    return [name for name in outputs if isinstance(name, str) and "/" not in name and not name.startswith(".")]


def ensure(stage: str, cfg: dict, run_dir) -> list:
    """Bring ``stage`` and every earlier stage in ``run_dir`` up to date with ``cfg``; return the stages run.

    The first stage whose manifest is missing or does not match (:func:`stale_reason`) reruns, with every stage
    after it up to ``stage``; later stages' manifests are removed (they no longer match their inputs). One log
    line says why.
    """
    cfg = resolve(cfg)                  # idempotent on a resolved configuration; names a bad key otherwise
    run_dir = Path(run_dir)
    fresh = not run_dir.exists()
    run_dir.mkdir(parents=True, exist_ok=True)
    try:
        return _ensure(stage, cfg, run_dir)
    except BaseException:
        if fresh:                       # a failure in a new folder leaves no folder behind
            shutil.rmtree(run_dir, ignore_errors=True)
        raise


def _ensure(stage: str, cfg: dict, run_dir: Path) -> list:
    runfolder.remove_leftovers(run_dir, "stage-")      # a killed earlier call's temporary stage folders
    todo = STAGES[:STAGES.index(stage) + 1]
    ran = []
    for k, name in enumerate(todo):
        if not ran:
            reason = stale_reason(name, cfg, run_dir)
            if reason is None:
                continue
            first, last = STAGES.index(name) + 1, STAGES.index(stage) + 1
            if any((run_dir / manifest_name(s)).exists() for s in STAGES[k:]):   # results were there: say why
                log.info("%s: rerunning stage%s: %s", run_dir,
                         f"s {first}-{last}" if last > first else f" {first}", reason)
            for later in STAGES[k + 1:]:       # (run_stage replaces this stage's own manifest)
                (run_dir / manifest_name(later)).unlink(missing_ok=True)
        run_stage(name, cfg, run_dir)
        ran.append(name)
    return ran


def default_run_dir(cfg: dict) -> Path:
    """``cfg["run_dir"]`` or ``runs/<name>`` (:func:`swimlib.paths.runs_dir`): one folder per run name, shared by
    the notebooks and ``python -m swimlib run``."""
    return Path(cfg["run_dir"]) if cfg.get("run_dir") else runs_dir() / cfg["name"]


def prepare(config: dict | None, run_dir, stage: str) -> tuple:
    """What every notebook does first: resolve ``config`` (an unknown key is an error naming the valid ones), use
    ``run_dir`` or, if empty, ``runs/<name>`` (shared by all notebooks), and :func:`ensure` ``stage`` there.
    Returns ``(cfg, run_dir)``."""
    cfg = resolve(config)
    run_dir = Path(run_dir) if run_dir else default_run_dir(cfg)
    ensure(stage, cfg, run_dir)
    return cfg, run_dir


def key_results(summary_path) -> dict:
    """The few numbers a sweep comparison table shows, from a ``summary.json``."""
    summary = read_json(summary_path)
    out = {"cycle_s": round(summary["cycle"]["duration_s"], 3),
           "max_residual": f"{summary['max_constraint_residual']:.1e}"}
    for row in summary.get("table7_1", []):
        out[f"{row['joint']}_{row['side']}_peak_force_N"] = round(row["peak_force_N"], 1)
        out[f"{row['joint']}_{row['side']}_torque_p2p_Nm"] = round(row["torque_peak_to_peak_Nm"], 1)
    return out


def _reusable(stage: str, cfg: dict, folders, inputs_dir: Path):
    """The first folder of ``folders`` whose ``stage`` results are valid for ``cfg`` and the inputs in
    ``inputs_dir``."""
    for folder in folders:
        folder = Path(folder)
        if folder.is_dir() and stale_reason(stage, cfg, folder, inputs_dir=inputs_dir) is None:
            return folder
    return None


def _copy_stage(stage: str, source: Path, run_dir: Path) -> None:
    names = list(read_json(source / manifest_name(stage))["outputs_sha256"])
    for name in names + [manifest_name(stage)]:      # the manifest last
        runfolder.copy_into(source / name, run_dir / name)


def adopt(cfg: dict, run_dir, folders) -> list:
    """Copy into ``run_dir`` every stage, in order, whose results in one of ``folders`` are valid for ``cfg`` and
    for what ``run_dir`` already holds; return the stages copied. E.g. a report of a sweep adopts stages 1-2 from
    the previous sweep value's report before its notebooks run (their :func:`ensure` then skips them)."""
    cfg = resolve(cfg)
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    adopted = []
    for stage in STAGES:
        if stale_reason(stage, cfg, run_dir) is None:
            continue                                   # already up to date here
        source = _reusable(stage, cfg, folders, run_dir)
        if source is None:
            break
        for later in STAGES[STAGES.index(stage):]:
            (run_dir / manifest_name(later)).unlink(missing_ok=True)
        _copy_stage(stage, source, run_dir)
        adopted.append(stage)
    return adopted


def run(cfg: dict | None = None, run_dir=None, progress=None, reuse=(), parallel: bool = True) -> Path:
    """Run the whole chain (no notebooks) into ``run_dir``; return it.

    The stages write into a temporary folder beside ``run_dir`` that replaces it only when all succeeded, so a
    failed run leaves a previous result untouched (:func:`swimlib.runfolder.staged`). A stage whose up-to-date
    results (valid manifest for this configuration and these inputs) are in one of the ``reuse`` folders is copied
    from there instead of recomputed, e.g. stages 1-2 in a sweep over a fluid coefficient. With ``parallel`` stage
    1's residual analysis overlaps stages 2-4 in a forked process where that is safe (:mod:`swimlib.background`);
    the files are the same either way. The manifests are written last, once every file is complete (nothing sees
    the folder before it moves into place).
    """
    from swimlib.config import require_water    # free swimming: rho = 0 is for simulate only
    require_water(cfg)
    cfg = resolve(cfg)
    run_dir = Path(run_dir or default_run_dir(cfg))
    say = (lambda text: print(text, file=progress, flush=True)) if progress is not None else log.info
    times, reused, outputs, pending = {}, [], {}, {}
    with runfolder.staged(run_dir) as work, (background.tasks() if parallel else contextlib.nullcontext()) as pool:
        (work / "config.json").write_text(json.dumps(cfg, indent=1, sort_keys=True))
        for k, stage in enumerate(STAGES, 1):
            t0 = time.perf_counter()
            source = _reusable(stage, cfg, reuse, work)
            if source is not None:
                _copy_stage(stage, source, work)
                reused.append(stage)
                say(f"[{k}/{len(STAGES)}] {stage}: reused from {source}")
                times[f"{stage}_s"] = time.perf_counter() - t0
                continue
            say(f"[{k}/{len(STAGES)}] {stage} ...")
            before = set(_stage_outputs(work))
            extra = {"tasks": pool} if stage == "markers" else {}
            result = STAGE_FUNCTIONS[stage](cfg, work, work, **extra)
            late = result.get("background", {}) if isinstance(result, dict) else {}
            times[f"{stage}_s"] = time.perf_counter() - t0
            outputs[stage] = sorted((set(_stage_outputs(work)) - before - set(pending)) | set(late))
            pending.update(late)
        for task in pending.values():
            task.result()                    # re-raises the background work's error
        if STAGES[-1] in outputs:
            summary = read_json(work / "summary.json")
            summary["stage_times_s"] = times
            summary["reused_stages"] = reused
            _write_json(work / "summary.json", summary)
        for stage in outputs:                # (reused stages brought their manifests)
            write_manifest(stage, cfg, work, work, outputs[stage])
    return run_dir


__all__ = ["run", "ensure", "prepare", "adopt", "stale_reason", "run_stage", "default_run_dir", "process_markers",
           "analyse_kinematics", "compute_hydrodynamics", "compute_inverse_dynamics", "key_results",
           "load_kinematics", "load_processed", "read_csv", "write_csv"]
