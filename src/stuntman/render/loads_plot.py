"""``loads.png``: the loads audit over time (``sim.loads``), one column of panels per character.

Panels: contact force by body group in body weights (head, trunk = pelvis + torso, hands, feet, the
rest; each the largest of its bodies), with the landing tolerance per foot; joint-stop torques of the
neck (against the Nij flexion / extension intercepts) and the largest other stop torque; head impacts
(peak g) as markers. Time spans stepped at the physics rate are shaded.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from stuntman.sim.loads import NECK_JOINTS, TOLERANCES

FIGURE_DPI = 90
GROUPS = {"head": ("head",), "trunk": ("pelvis", "torso"), "hands": ("hand_l", "hand_r", "forearm_l", "forearm_r"),
          "feet": ("foot_l", "foot_r")}


def _shade(ax, t, refined):
    if refined.any():
        edges = np.flatnonzero(np.diff(np.concatenate([[0], refined.astype(int), [0]])))
        for a, b in zip(edges[::2], edges[1::2]):
            ax.axvspan(t[a], t[min(b, len(t) - 1)], color="0.9", lw=0)


def plot_loads(series: dict, summary: dict, path: str | Path) -> None:
    names = list(summary["characters"])
    t, refined = series["time"], series["refined"]
    fig = Figure(figsize=(7 * len(names), 7), dpi=FIGURE_DPI)
    FigureCanvasAgg(fig)
    for k, name in enumerate(names):
        c = summary["characters"][name]
        loads = c["audit"]["loads"]
        bodies = list(loads["contact_peak_bw"])
        hinges = list(loads["joint_stop_peak_nm"])
        F = series[f"force_bw_{name}"]
        S = series[f"stop_nm_{name}"]
        ax1 = fig.add_subplot(2, len(names), k + 1)
        _shade(ax1, t, refined)
        used = set()
        for g, members in GROUPS.items():
            cols = [bodies.index(b) for b in members if b in bodies]
            used.update(cols)
            if cols:
                ax1.plot(t, F[:, cols].max(axis=1), lw=0.8, label=g)
        rest = [j for j in range(len(bodies)) if j not in used]
        if rest:
            ax1.plot(t, F[:, rest].max(axis=1), lw=0.8, label="other")
        ax1.axhline(TOLERANCES["landing_force"].limit, color="r", ls="--", lw=0.8, label="landing tolerance (per foot)")
        hits = loads["head_impacts"]
        if hits:
            ax1.scatter([ep["t"] for ep in hits], [-0.3] * len(hits), marker="^", s=12, color="purple",
                        label=f"head impacts (max {max(ep['peak_g'] for ep in hits):.0f} g)")
        ax1.set_ylabel("contact force (body weights)")
        ax1.set_title(f"{name}: loads (grey: physics rate)", fontsize=9)
        ax1.legend(fontsize=7, loc="upper right")
        ax2 = fig.add_subplot(2, len(names), len(names) + k + 1, sharex=ax1)
        _shade(ax2, t, refined)
        neck = [hinges.index(j) for j in NECK_JOINTS if j in hinges]
        if neck:
            sel = S[:, neck]
            ax2.plot(t, (-sel.min(axis=1)).clip(min=0), lw=0.8, label="neck stop, flexion")
            ax2.plot(t, sel.max(axis=1).clip(min=0), lw=0.8, label="neck stop, extension")
            ax2.axhline(TOLERANCES["neck_flexion_moment"].limit, color="r", ls="--", lw=0.8)
            ax2.axhline(TOLERANCES["neck_extension_moment"].limit, color="m", ls="--", lw=0.8)
        others = [j for j in range(len(hinges)) if j not in neck]
        if others:
            ax2.plot(t, np.abs(S[:, others]).max(axis=1), lw=0.8, color="0.4", label="largest other stop")
        ax2.set_ylabel("joint-stop torque (N m)")
        ax2.set_xlabel("time (s)")
        ax2.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(path)
