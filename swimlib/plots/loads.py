"""Figures of the lower-limb joint loads (thesis Chapter 7): hip torque beside Nakashima et al. (2015) (Fig. 7-3),
the pelvis residuals, loads per stroke phase, and the fluid components' shares and torque parts."""
from __future__ import annotations

from typing import Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np

from swimlib.plots.core import COLOURS, LABELS, OTHER_COLOURS, cycle_plot, legend_above, phase_boundaries

AXES = ("X (lateral)", "Y (swimming dir.)", "Z (up)")


def hip_vs_nakashima(pct, loads: Mapping[str, np.ndarray], table71, nakashima_p2p: float):
    """Left: both hip torques over the cycle with Nakashima et al.'s (2015) peak-to-peak amplitude as a band about
    the left hip's mid-range (their curve is not available). Right: the peak-to-peak amplitudes, ours and the
    thesis' (``table71``: :func:`swimlib.analysis.table7_1_comparison`) beside Nakashima's."""
    hip_left = loads["hip_left_torque_Nm"]
    mid = 0.5 * (hip_left.max() + hip_left.min())
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.6), gridspec_kw={"width_ratios": [2.0, 1], "wspace": 0.3})
    cycle_plot(ax, pct, {"left hip (ours)": hip_left, "right hip (ours)": loads["hip_right_torque_Nm"]},
               LABELS[("hip", "torque")],
               reference_lines={f"Nakashima 2015: amplitude {nakashima_p2p:g} N m p-p (curve not available)":
                                (np.array([0.0, 100.0]), np.full(2, mid - nakashima_p2p / 2),
                                 np.full(2, mid + nakashima_p2p / 2))}, legend=False)
    legend_above(ax, ncol=2)
    ax.set_title("Hip torque over the cycle", pad=48)
    p2p = table71["torque_peak_to_peak_Nm"]
    names = ["ours\nleft", "ours\nright", "thesis\nleft", "thesis\nright", "Nakashima\n2015 (left)"]
    values = [p2p.loc[("hip", "left"), "ours"], p2p.loc[("hip", "right"), "ours"],
              p2p.loc[("hip", "left"), "thesis"], p2p.loc[("hip", "right"), "thesis"], nakashima_p2p]
    colours = [COLOURS["left"], COLOURS["right"], "#8fb3d9", "#e0a39b", COLOURS["reference"]]
    bars = bx.bar(names, values, color=colours)
    bx.bar_label(bars, labels=[f"{v:.1f}" for v in values], fontsize=9)
    bx.set_ylabel("Hip torque peak-to-peak [N m]")
    bx.set_xlabel("source (thesis = LABIOMEP-UP trial)")
    bx.set_title("Peak-to-peak amplitude", pad=48)
    bx.tick_params(axis="x", labelsize=8)
    fig.suptitle("Left-hip torque against Nakashima et al. (2015) (cf. thesis Fig. 7-3)", y=1.13)
    return fig


def pelvis_residuals(pct, residual_force, residual_moment, weight_N: float, phases: Sequence[tuple]):
    """Pelvis residual force (% body weight) and moment (N m) per global axis and in magnitude over the cycle."""
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(8, 8.6), sharex=True, gridspec_kw={"hspace": 0.35})
    cycle_plot(ax, pct, {**{f"F{a}": 100 * residual_force[:, k] / weight_N for k, a in enumerate(AXES)},
                         "|F|": 100 * np.linalg.norm(residual_force, axis=1) / weight_N},
               "Residual force [% body weight]", phases=phases, title="Pelvis residual force (global axes)")
    cycle_plot(bx, pct, {**{f"M{a}": residual_moment[:, k] for k, a in enumerate(AXES)},
                         "|M|": np.linalg.norm(residual_moment, axis=1)},
               "Residual moment [N m]", title="Pelvis residual moment (global axes, about the pelvis COM)")
    phase_boundaries(bx, phases)
    ax.set_xlabel("")
    fig.align_ylabels((ax, bx))
    return fig


def phase_budget(force_mean, torque_mean, durations: Mapping[str, float]):
    """Grouped bars: the mean force magnitude and the mean torque of each joint in each phase (``*_mean``:
    :func:`swimlib.analysis.phase_budget_table` with ``stat="mean"``)."""
    phase_names = list(force_mean.columns)
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(9, 7.4), sharex=True)
    x = np.arange(len(force_mean.index))
    width = 0.8 / len(phase_names)
    for k, name in enumerate(phase_names):
        colour = OTHER_COLOURS[k % len(OTHER_COLOURS)]
        label = f"{name.replace('entry_and_stretch', 'entry&stretch')} ({durations[name]:.2f} s)"
        offset = (k - (len(phase_names) - 1) / 2) * width
        ax.bar(x + offset, force_mean[name], width, color=colour, label=label)
        bx.bar(x + offset, torque_mean[name], width, color=colour, label=label)
    ax.set_ylabel("Mean force in phase [N] (magnitude)")
    bx.set_ylabel("Mean torque in phase [N m]\n(hip ext. +, knee flex. +, ankle plantarfl. +)")
    bx.axhline(0, color="0.5", linewidth=0.8)
    bx.set_xticks(x, [n.replace(" ", "\n") for n in force_mean.index])
    bx.set_xlabel("joint and side")
    ax.set_title("Loads per phase of the left-hand stroke (Table 5-1 phases)", pad=48)
    legend_above(ax)
    return fig


def fluid_component_parts(share, parts_rms):
    """Left: stacked share of each fluid component per leg body (``share``:
    :func:`swimlib.analysis.component_share_per_body`). Right: RMS of each part of the flexion-axis torques
    (``parts_rms``: :func:`swimlib.analysis.torque_parts_rms`)."""
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.6), gridspec_kw={"width_ratios": [1, 1.5]})
    components = [c for c in share.columns if c != "sum_N"]
    left = np.zeros(len(share))
    for k, c in enumerate(components):
        ax.barh(share.index, share[c], left=left, color=OTHER_COLOURS[k], label=c.replace("_", " "))
        left += share[c].to_numpy()
    ax.set_xlabel("Share of mean component magnitude [%]")
    ax.set_ylabel("leg body")
    ax.invert_yaxis()
    ax.set_xlim(0, 100)
    ax.set_title("Fluid-force components per leg body", pad=44)
    legend_above(ax, ncol=2)
    names = [n for n in parts_rms.columns if n not in ("gravity+buoyancy", "total")]
    x = np.arange(len(parts_rms.index))
    width = 0.8 / len(names)
    for k, name in enumerate(names):
        colour = "0.3" if name == "inertia" else ("0.65" if name == "gravity" else OTHER_COLOURS[k - 2])
        bx.bar(x + (k - (len(names) - 1) / 2) * width, parts_rms[name], width, color=colour,
               label=name.replace("_", " "))
    bx.set_xticks(x, [n.replace(" ", "\n") for n in parts_rms.index])
    bx.set_xlabel("joint and side")
    bx.set_ylabel("RMS of the torque part [N m]")
    bx.set_title("Parts of the flexion-axis torques (RMS over the cycle)", pad=44)
    legend_above(bx)
    return fig
