"""Plots made in each run directory from its record: COM against the support, head height, scores.

``write_run_plots(RUN_DIR)`` reads ``trajectory.npz``, ``model.xml`` and (if present) ``events.jsonl``
and writes

``com.png``          per character: COM x (and y for a 3-D character) with the support polygon's extent
                     along that axis as a band, the COM velocity, and time spans where the COM's ground
                     projection is outside the support shaded red; for a 3-D character also a top view of
                     the COM track and the support polygon once a second.
``head_height.png``  the head's height (z of the centre of mass of body ``<character>/head``) over time.
``scores.png``       every controller's score (the 10 Hz samples ``scores_<c>`` over ``score_time_<c>``),
                     one line per controller, on bands showing the active controller (each controller
                     in its colour from ``render.colors``, as on the timeline, video and replay page).

Pushes and failures are marked on every time axis. The support is reconstructed from the record, not
read from the live sensors (``render`` only reads records): for each sample the recorded ``qpos`` is set
on the compiled model, ``mj_kinematics`` + ``mj_collision`` find the contacts, and the support is the
convex hull of the contact points between the character's foot geoms (bodies ``<character>/foot_*``)
and anything that is not the character, plus the foot spheres within ``FOOT_SPHERE_TOLERANCE_M`` of
the ground under a foot in contact (as ``sim.sensors`` does). Samples are taken at up to
``SUPPORT_RATE_HZ``. A planar character's support is the interval of those points along x.
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from stuntman.sim.record import load_trajectory, read_events, trajectory_keys

from .replay import require_run_files
from .colors import controller_colour, rgb01
from .timeline import controller_segments

SUPPORT_RATE_HZ = 50.0
FOOT_SPHERE_TOLERANCE_M = 0.003  # sim.sensors.FOOT_CONTACT_TOLERANCE_M
TOP_VIEW_PERIOD_S = 1.0  # support polygon outlines in the top view, one per this many seconds
MAX_TOP_VIEW_OUTLINES = 120  # at most this many (a long run's outlines are spread over it)
FIGURE_DPI = 90
PANEL_WIDTH_IN = 7.0
PANEL_HEIGHT_IN = 2.1
OUTSIDE_COLOUR = "#d62728"
OUTSIDE_ALPHA = 0.12
SUPPORT_COLOUR = "#2ca02c"
SUPPORT_ALPHA = 0.25
EVENT_LINES = {"push": ("#d62728", "--"), "failure": ("black", ":")}
LINE_DARKEN = 0.65  # score lines use the controller's timeline colour, darkened
PLOT_FILES = ("com.png", "head_height.png", "scores.png")
MAX_PLOT_SAMPLES = 10_000  # trajectory samples read for the plots (100 s at 100 Hz, ~16 per pixel column of a
# panel); longer runs are decimated, so the plots of a run of any length take bounded memory and time


def _events(run_dir: Path) -> list[dict]:
    path = run_dir / "events.jsonl"
    if not path.is_file():
        return []
    return read_events(path)


def _hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (Andrew's monotone chain) of (n, 2) points."""
    pts = np.unique(np.round(points, 9), axis=0)
    if len(pts) <= 2:
        return pts

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    denom = float(ab @ ab)
    s = 0.0 if denom == 0.0 else min(1.0, max(0.0, float((p - a) @ ab) / denom))
    return float(np.hypot(*(p - (a + s * ab))))


def signed_margin(hull: np.ndarray, p: np.ndarray) -> float:
    """Signed distance of ``p`` to the boundary of a CCW convex polygon: > 0 inside, < 0 outside.

    A point or a segment has no inside (minus the distance to it); no points gives -inf.
    """
    k = len(hull)
    if k == 0:
        return -math.inf
    if k == 1:
        return -float(np.hypot(*(p - hull[0])))
    if k == 2:
        return -_segment_distance(p, hull[0], hull[1])
    nxt = np.roll(hull, -1, axis=0)
    edges = nxt - hull
    rel = p - hull
    dist = (edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0]) / np.hypot(edges[:, 0], edges[:, 1])
    if np.all(dist >= 0.0):
        return float(dist.min())
    return -min(_segment_distance(p, hull[i], nxt[i]) for i in range(k))


class _Character:
    """Model indices of one character: its bodies, foot geoms and foot spheres, head, planarity."""

    def __init__(self, m: mujoco.MjModel, name: str):
        self.name = name
        prefix = f"{name}/"
        bodies = [b for b in range(m.nbody) if m.body(b).name.startswith(prefix)]
        self.bodies = set(bodies)
        self.foot_geoms = {g for g in range(m.ngeom)
                           if m.body(int(m.geom_bodyid[g])).name.startswith(f"{prefix}foot")
                           or m.geom(g).name.startswith(f"{prefix}foot_")}
        self.spheres = [g for g in self.foot_geoms if int(m.geom_type[g]) == int(mujoco.mjtGeom.mjGEOM_SPHERE)]
        head = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{prefix}head")
        self.head = int(head) if head >= 0 else None
        roots = [b for b in bodies if int(m.body_parentid[b]) == 0]
        free = int(mujoco.mjtJoint.mjJNT_FREE)
        self.planar = not any(int(m.jnt_type[j]) == free for b in roots
                              for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b]))


def _foot_points(m: mujoco.MjModel, d: mujoco.MjData, ch: _Character) -> np.ndarray:
    """Ground-plane points of the character's support at the current state (after mj_collision)."""
    pts, touching, ground_z = [], set(), {}
    for i in range(d.ncon):
        g1, g2 = int(d.contact.geom1[i]), int(d.contact.geom2[i])
        for foot, other in ((g1, g2), (g2, g1)):
            if foot in ch.foot_geoms and int(m.geom_bodyid[other]) not in ch.bodies:
                p = d.contact.pos[i]
                pts.append((float(p[0]), float(p[1])))
                touching.add(foot)
                ground_z.setdefault(int(m.geom_bodyid[foot]), float(p[2]))
    for g in ch.spheres:
        body = int(m.geom_bodyid[g])
        if g in touching or body not in ground_z:
            continue
        c = d.geom_xpos[g]
        if c[2] - float(m.geom_size[g][0]) - ground_z[body] < FOOT_SPHERE_TOLERANCE_M:
            pts.append((float(c[0]), float(c[1])))
    return np.array(pts, dtype=float).reshape(-1, 2)


def reconstruct(run_dir: str | Path) -> dict:
    """Head heights at every sample and the support at up to SUPPORT_RATE_HZ, per character.

    Returns ``{"time", "characters": {c: {"head_z" (N,), "support_time" (K,), "support_lo" (K, 2),
    "support_hi" (K, 2) (NaN without contact), "margin" (K,) (signed distance of the COM's ground
    projection to the support's boundary, > 0 inside, -inf without contact), "outside" (K,) bool
    (margin <= 0), "hulls" [(K_i, 2)], "com" (N, 3), "planar"}}}``.
    """
    run_dir = require_run_files(run_dir, ("trajectory.npz", "model.xml"))
    traj = load_trajectory(run_dir, keys=[k for k in trajectory_keys(run_dir) if k in ("time", "qpos", "characters")
                                          or k.startswith("com_")], max_samples=MAX_PLOT_SAMPLES)
    m = mujoco.MjModel.from_xml_path(str(run_dir / "model.xml"))
    d = mujoco.MjData(m)
    times = np.asarray(traj["time"], dtype=float)
    qpos = np.asarray(traj["qpos"], dtype=float)
    names = [str(c) for c in traj["characters"]]
    chars = [_Character(m, c) for c in names]
    n = len(times)
    dt = float(np.median(np.diff(times))) if n > 1 else 1.0
    stride = max(1, int(math.ceil((1.0 / dt) / SUPPORT_RATE_HZ - 1e-9))) if dt > 0 else 1
    support_idx = set(range(0, n, stride)) | ({n - 1} if n else set())
    out = {c.name: {"head_z": np.full(n, np.nan), "support_time": [], "support_lo": [], "support_hi": [],
                    "margin": [], "hulls": [], "com": np.asarray(traj[f"com_{c.name}"], dtype=float),
                    "planar": c.planar} for c in chars}
    for i in range(n):
        d.qpos[:] = qpos[i]
        mujoco.mj_kinematics(m, d)
        for c in chars:
            if c.head is not None:
                out[c.name]["head_z"][i] = d.xipos[c.head, 2]
        if i not in support_idx:
            continue
        mujoco.mj_collision(m, d)
        for c in chars:
            rec = out[c.name]
            pts = _foot_points(m, d, c)
            com = rec["com"][i]
            rec["support_time"].append(times[i])
            if len(pts) == 0:
                rec["support_lo"].append((np.nan, np.nan))
                rec["support_hi"].append((np.nan, np.nan))
                rec["margin"].append(-math.inf)
                rec["hulls"].append(np.zeros((0, 2)))
                continue
            lo, hi = pts.min(axis=0), pts.max(axis=0)
            rec["support_lo"].append(tuple(lo))
            rec["support_hi"].append(tuple(hi))
            if c.planar:
                rec["margin"].append(float(min(com[0] - lo[0], hi[0] - com[0])))
                rec["hulls"].append(np.array([[lo[0], 0.0], [hi[0], 0.0]]))
            else:
                hull = _hull(pts)
                rec["margin"].append(signed_margin(hull, com[:2]))
                rec["hulls"].append(hull)
    for rec in out.values():
        rec["support_time"] = np.array(rec["support_time"], dtype=float)
        rec["support_lo"] = np.array(rec["support_lo"], dtype=float).reshape(-1, 2)
        rec["support_hi"] = np.array(rec["support_hi"], dtype=float).reshape(-1, 2)
        rec["margin"] = np.array(rec["margin"], dtype=float)
        rec["outside"] = ~(rec["margin"] > 0.0)
    return {"time": times, "characters": out}


def _spans(t: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """Maximal time intervals where ``mask`` holds (each sample covers up to the next one)."""
    spans, start = [], None
    for i, on in enumerate(mask):
        if on and start is None:
            start = t[i]
        elif not on and start is not None:
            spans.append((start, t[i]))
            start = None
    if start is not None:
        spans.append((start, t[-1]))
    return spans


def _mark_events(ax, events: list[dict], character: str) -> None:
    """One vertical line per event, drawn as one collection per event kind (a figure's size does not grow
    with the number of events of a long run)."""
    times: dict[str, list[float]] = {}
    for e in events:
        kind = e.get("event")
        if kind in EVENT_LINES and str(e.get("character")) == character and "t" in e:
            times.setdefault(kind, []).append(float(e["t"]))
    for kind, ts in times.items():
        colour, style = EVENT_LINES[kind]
        ax.vlines(ts, 0.0, 1.0, transform=ax.get_xaxis_transform(), colors=colour, linestyles=style,
                  linewidth=0.9, alpha=0.8)


def _figure(rows: int, cols: int, height_scale: float = 1.0) -> tuple[Figure, np.ndarray]:
    """A standalone Agg figure (no pyplot state) with a fixed grid layout (cheaper than a layout engine)."""
    height_in = PANEL_HEIGHT_IN * rows * height_scale + 0.6
    fig = Figure(figsize=(PANEL_WIDTH_IN * cols, height_in), dpi=FIGURE_DPI)
    FigureCanvasAgg(fig)
    axes = np.atleast_2d(fig.subplots(rows, cols, squeeze=False))
    fig.subplots_adjust(left=0.1 / cols, right=1 - 0.03 / cols, bottom=0.55 / height_in, top=1 - 0.35 / height_in,
                        hspace=0.5, wspace=0.25)
    return fig, axes


def _plot_com(recon: dict, events: list[dict], path: Path) -> Path:
    chars = recon["characters"]
    t = recon["time"]
    any_3d = any(not r["planar"] for r in chars.values())
    rows = 4 if any_3d else 2
    fig, axes = _figure(rows, len(chars), 1.0 if not any_3d else 1.1)
    for col, (name, rec) in enumerate(chars.items()):
        com = rec["com"]
        vel = np.gradient(com, t, axis=0) if len(t) > 1 else np.zeros_like(com)
        st, lo, hi = rec["support_time"], rec["support_lo"], rec["support_hi"]
        spans = _spans(st, rec["outside"])
        labels = ["x", "y"] if not rec["planar"] else ["x"]
        for row, axis_name in enumerate(labels):
            ax = axes[row, col]
            ok = ~np.isnan(lo[:, row])
            ax.fill_between(st, lo[:, row], hi[:, row], where=ok, step="post", color=SUPPORT_COLOUR,
                            alpha=SUPPORT_ALPHA, linewidth=0, label=f"support {axis_name} extent")
            ax.plot(t, com[:, row], color="black", linewidth=1.2, label=f"COM {axis_name}")
            ax.set_ylabel(f"{axis_name} [m]")
            ax.set_title(f"{name}: COM {axis_name} and the support polygon's extent", fontsize=10)
        vrow = len(labels)
        ax = axes[vrow, col]
        for k, (axis_name, colour) in enumerate(zip("xyz", ("#1f77b4", "#ff7f0e", "#2ca02c"))):
            if rec["planar"] and axis_name == "y":
                continue
            ax.plot(t, vel[:, k], color=colour, linewidth=1.0, label=f"v{axis_name}")
        ax.set_ylabel("velocity [m/s]")
        ax.set_title(f"{name}: COM velocity", fontsize=10)
        for r in range(vrow + 1):
            a = axes[r, col]
            for s0, s1 in spans:
                a.axvspan(s0, s1, color=OUTSIDE_COLOUR, alpha=OUTSIDE_ALPHA, linewidth=0)
            _mark_events(a, events, name)
            a.set_xlim(t[0], t[-1])
            a.grid(alpha=0.3)
        axes[0, col].axvspan(0, 0, color=OUTSIDE_COLOUR, alpha=OUTSIDE_ALPHA, label="COM outside support")
        axes[0, col].legend(fontsize=7, loc="best")
        axes[vrow, col].legend(fontsize=7, loc="best", ncol=3)
        axes[vrow, col].set_xlabel("time [s]")
        for r in range(vrow + 1, rows):
            axes[r, col].axis("off")
        if not rec["planar"]:
            top = axes[rows - 1, col]
            top.axis("on")
            top.plot(com[:, 0], com[:, 1], color="black", linewidth=1.0, label="COM ground track")
            next_t = -np.inf
            span = float(st[-1] - st[0]) if len(st) else 0.0
            period = max(TOP_VIEW_PERIOD_S, span / MAX_TOP_VIEW_OUTLINES)  # long runs: fewer outlines
            outlines = []
            for ts, hull in zip(st, rec["hulls"]):
                if ts >= next_t and len(hull) >= 3:
                    outlines.append(np.vstack([hull, hull[:1]]))
                    next_t = ts + period
            if outlines:
                top.add_collection(LineCollection(outlines, colors=SUPPORT_COLOUR, linewidths=0.8, alpha=0.8))
            top.plot([], [], color=SUPPORT_COLOUR, label=f"support polygon every {period:g} s")
            top.set_aspect("equal", adjustable="datalim")
            top.set_xlabel("x [m]")
            top.set_ylabel("y [m]")
            top.set_title(f"{name}: top view", fontsize=10)
            top.legend(fontsize=7, loc="best")
            top.grid(alpha=0.3)
    fig.savefig(path, format="png")
    return path


def _plot_head(recon: dict, events: list[dict], path: Path) -> Path:
    t = recon["time"]
    fig, axes = _figure(1, 1, 1.3)
    ax = axes[0, 0]
    for name, rec in recon["characters"].items():
        line, = ax.plot(t, rec["head_z"], linewidth=1.3, label=f"{name} head")
        for e in events:
            if str(e.get("character")) == name and e.get("event") in EVENT_LINES and "t" in e:
                z = np.interp(float(e["t"]), t, rec["head_z"])
                ax.plot([float(e["t"])], [z], marker="x" if e["event"] == "failure" else "^",
                        color=EVENT_LINES[e["event"]][0], linestyle="none")
    for kind, (colour, _) in EVENT_LINES.items():
        if any(e.get("event") == kind for e in events):
            ax.plot([], [], marker="x" if kind == "failure" else "^", color=colour, linestyle="none", label=kind)
    ax.set_ylim(bottom=0.0)
    ax.set_xlim(t[0], t[-1])
    ax.set_xlabel("time [s]")
    ax.set_ylabel("head height [m]")
    ax.set_title("head height (centre of mass of the head body)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.savefig(path, format="png")
    return path


def _darken(colour: str, factor: float = LINE_DARKEN) -> tuple:
    return tuple(v * factor for v in rgb01(colour))


def _plot_scores(run_dir: Path, events: list[dict], path: Path) -> Path:
    traj = load_trajectory(run_dir, keys=("characters", "time"), max_samples=MAX_PLOT_SAMPLES)
    traj.update(load_trajectory(run_dir, keys=[k for k in trajectory_keys(run_dir) if k.startswith("score")
                                                or k.startswith("controllers_")]))
    names = [str(c) for c in traj["characters"]]
    t_end = float(traj["time"][-1]) if len(traj["time"]) else 0.0
    segments = controller_segments(events, t_end) if events else {}
    fig, axes = _figure(len(names), 1, 1.2)
    for row, c in enumerate(names):
        ax = axes[row, 0]
        controllers = [str(n) for n in traj[f"controllers_{c}"]]
        for t0, t1, active in segments.get(c, []):
            ax.axvspan(t0, t1, color=controller_colour(active), alpha=0.45, linewidth=0)
        if f"scores_{c}" in traj and len(traj[f"score_time_{c}"]):
            st = np.asarray(traj[f"score_time_{c}"], dtype=float)
            sc = np.asarray(traj[f"scores_{c}"], dtype=float).reshape(len(st), -1)
            for k, name in enumerate(controllers):
                ax.step(st, sc[:, k], where="post", linewidth=1.4, color=_darken(controller_colour(name)), label=name)
        _mark_events(ax, events, c)
        ax.set_xlim(0.0, t_end if t_end > 0 else 1.0)
        ax.set_ylim(bottom=-0.5)
        ax.set_ylabel("score")
        ax.set_title(f"{c}: controller scores (bands: active controller)", fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    axes[-1, 0].set_xlabel("time [s]")
    fig.savefig(path, format="png")
    return path


def write_run_plots(run_dir: str | Path) -> list[Path]:
    """Write com.png, head_height.png and scores.png into ``run_dir``; return their paths.

    Needs ``trajectory.npz`` and ``model.xml`` (RunDirError, a FileNotFoundError, otherwise);
    ``events.jsonl`` adds the event marks and active-controller bands.
    """
    run_dir = require_run_files(run_dir, ("trajectory.npz", "model.xml"))
    events = _events(run_dir)
    recon = reconstruct(run_dir)
    return [_plot_com(recon, events, run_dir / PLOT_FILES[0]),
            _plot_head(recon, events, run_dir / PLOT_FILES[1]),
            _plot_scores(run_dir, events, run_dir / PLOT_FILES[2])]
