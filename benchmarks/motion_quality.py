"""Human-motion figures of issue 15, each beside its human anchor (with the source) and the issue's target.

    python benchmarks/motion_quality.py                               # all sections, three bodies
    python benchmarks/motion_quality.py --sections getup walk --bodies default
    python benchmarks/motion_quality.py --md docs/motion_quality.md   # also write the Markdown table

Sections: ``getup`` (prone-to-standing from its nominal start, supine-rise, fig1: time to balance's
success, flight phases, trunk tilt while the knees are straight in the rise), ``walk`` (walk-3d, and the
2D walk of terminator: speed, cadence, step length / height, step width, double support, mean trunk
pitch, peak foot force), ``lean`` (lean-and-release forward / backward / sideways at several angles,
``--lean-seeds`` seeds each, the setup of benchmarks/step3d_table.py), ``falls`` (the ``falls`` scenario
in 8 directions: hand impact speed and peak hand force, head impacts) and ``stunts`` (kip and stairs-dive
neck loads). Bodies: ``default`` (the reference body: 1.74 m, 73 kg, male), ``small`` (1.55 m, BMI 18.5, female) and
``large`` (1.95 m, BMI 30, male): the ends of the body issue's range.

Every figure is measured from the run's record (events, 100 Hz qpos replayed with mj_kinematics, the
loads audit's contact forces per body part from MuJoCo contact sensors; stuntman.sim.motion_metrics),
seed 0 unless stated. The default run (all sections, three bodies, 2 workers) took 307 s wall on the
shared 2-core machine (lean: 6 seeds x 20 angles x 3 directions per body is the bulk). A figure passes (``ok``) when it meets the issue's target on that body; on the small and large body
the issue asks for within 20 % of the target (``near``).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))  # step3d_table: the lean-and-release setup

G = 9.81
BODIES = {"default": {}, "small": {"height": 1.55, "mass": round(18.5 * 1.55 ** 2, 1), "sex": "female"},
          "large": {"height": 1.95, "mass": round(30.0 * 1.95 ** 2, 1), "sex": "male"}}
from stuntman.characters.anthropometry import REFERENCE_HEIGHT_M as DEFAULT_HEIGHT_M  # noqa: E402
from stuntman.characters.anthropometry import REFERENCE_MASS_KG as DEFAULT_MASS_KG  # noqa: E402
SECTIONS = ("getup", "walk", "lean", "falls", "stunts")
LEANS_DEG = {"forward": (4, 6, 7, 8, 10, 12, 15), "backward": (4, 6, 8, 10, 12, 15), "sideways": (2, 3, 4, 6, 8, 12, 15)}
KNEE_STRAIGHT_DEG = 20.0  # knees flexed less than this: "straight legs"
STOOP_TILT_DEG = 45.0  # a trunk further than this from vertical on straight legs is a stoop
TRUNK_UP_DEG = 45.0  # "the trunk is up" for a flight phase in a get-up
WALK_SKIP_S = 2.0  # the walk's start-up is skipped (steady gait only)

SRC_GETUP = "Bohannon & Lusardi 2004 (adults 50-90: 4.1 +- 1.1 s); young adults ~2-3 s"
SRC_WALK = "adult level walking, self-selected speed (shared/reference/human-motion.md)"
SRC_LEAN = "Thelen et al. 1997 (one step: young 32.5, old 23.9 deg fwd); Carbonneau & Smeesters 2014 (fwd ~22 % > back/side)"
SRC_TOL = "sim.loads.TOLERANCES (Eppinger et al. 1999 Nij; FMVSS 208 HIC; Frykman 1967 radius 2-4 kN)"


@dataclasses.dataclass
class Figure:
    section: str
    name: str
    value: float | None
    unit: str
    anchor: str
    source: str
    lo: float | None = None  # the target: lo <= value <= hi
    hi: float | None = None
    note: str = ""

    def verdict(self, body: str) -> str:
        if self.lo is None and self.hi is None:
            return "-"
        if self.value is None or (isinstance(self.value, float) and math.isnan(self.value)):
            return "FAIL"
        v = self.value
        if (self.lo is None or v >= self.lo) and (self.hi is None or v <= self.hi):
            return "ok"
        if body != "default":  # the other bodies: within 20 % of the target
            if (self.lo is None or v >= self.lo - 0.2 * abs(self.lo)) and (
                    self.hi is None or v <= self.hi + 0.2 * abs(self.hi)):
                return "near"
        return "FAIL"

    def target(self) -> str:
        if self.lo is not None and self.hi is not None:
            return f"{_num(self.lo)} to {_num(self.hi)}"
        if self.lo is not None:
            return f">= {_num(self.lo)}"
        if self.hi is not None:
            return f"<= {_num(self.hi)}"
        return "-"


# --- running and reading a record ----------------------------------------------------------------------
def _run(scenario, body: dict, seed: int = 0, params: dict | None = None):
    import stuntman

    return stuntman.run(scenario, seed=seed, write=False, params={**body, **(params or {})})


def _char(r):
    ch = r.world.characters[0]
    return ch, list(ch.body_names), r.loads[f"force_bw_{ch.name}"]


def _kin(r, bodies: list[str]):
    from stuntman.sim.motion_metrics import replay_bodies

    ch = r.world.characters[0]
    return replay_bodies(r.world.model, r.trajectory["qpos"], [f"{ch.name}/{b}" for b in bodies])


def _hinge(r, joint: str) -> np.ndarray:
    import mujoco

    ch = r.world.characters[0]
    j = mujoco.mj_name2id(r.world.model, mujoco.mjtObj.mjOBJ_JOINT, f"{ch.name}/{joint}")
    return r.trajectory["qpos"][:, r.world.model.jnt_qposadr[j]]


def _seq(r, n: int = 7) -> str:
    """The controller sequence, its first ``n`` entries (and how many more)."""
    seq = r.sequence()
    return " -> ".join(seq[:n]) + (f" ... ({len(seq) - n} more)" if len(seq) > n else "")


def _weight_n(r) -> float:
    return float(r.world.characters[0].mass) * G


def _first(events, event: str, controller: str | None = None, after: float = -1.0):
    return next((e["t"] for e in events if e["event"] == event and (controller is None or e["controller"] == controller)
                 and e["t"] >= after), None)


# --- get-up -------------------------------------------------------------------------------------------
def _getup_figures(r, label: str, start_ctrl: str, t_from: float) -> dict:
    """Flight phases and the stoop of one get-up run, from ``t_from`` to balance's success."""
    from stuntman.sim.motion_metrics import CONTACT_ON_BW, runs_of, tilt_deg

    t = r.trajectory["time"]
    _, names, F = _char(r)
    t_end = _first(r.events, "success", "balance", after=t_from)
    win = (t >= t_from) & (t <= (t_end if t_end is not None else t[-1]))
    kin = _kin(r, ["torso", "pelvis"])
    tilt = tilt_deg(kin[f"{r.world.characters[0].name}/torso"]["z"])
    air = (F.max(axis=1) < CONTACT_ON_BW) & (tilt < TRUNK_UP_DEG) & win
    flights = runs_of(t, air)
    knee = np.degrees(np.maximum(_hinge(r, "knee_flexion_l"), _hinge(r, "knee_flexion_r")))
    zp = kin[f"{r.world.characters[0].name}/pelvis"]["pos"][:, 2]
    risen = zp > 0.6 * zp[win][-1] if win.any() else np.zeros_like(win)
    straight = win & (knee < KNEE_STRAIGHT_DEG) & risen
    stoop = None if t_end is None else float(tilt[straight].max()) if straight.any() else 0.0  # never rose: n/a
    return {"flights": flights, "stoop_deg": stoop, "t_end": t_end}


def section_getup(body: dict) -> list[Figure]:
    from stuntman.controllers.getup.prone_to_standing import ProneToStanding
    from stuntman.scenarios.base import Scenario
    from stuntman.sim.motion_metrics import time_to_success

    out: list[Figure] = []
    prone = Scenario(name="mq-prone", description="prone-to-standing from its nominal start",
                     characters=[ProneToStanding.nominal_start("skeleton3d").character], duration_s=22.0,
                     pools={"c0": ["balance", "prone-to-standing", "default"]})
    runs = [("prone-to-standing", prone, "prone-to-standing", 5.0),
            ("supine-rise", "supine-rise", "supine-to-standing", 7.0), ("fig1", "fig1", None, 15.0)]
    for label, sc, ctrl, limit_s in runs:
        r = _run(sc, body)
        if ctrl is not None:
            t0 = _first(r.events, "activate", ctrl)
            dt = time_to_success(r.events, ctrl, "balance")
            what = f"{label}: activation of {ctrl} to balance's success"
        else:  # fig1: from the push to balance's success after the get-up
            t0 = _first(r.events, "push")
            t_up = _first(r.events, "activate", "prone-to-standing")
            dt = None if t0 is None or t_up is None else time_to_success(r.events, "", "balance", t_start_s=t_up)
            dt = None if dt is None else dt + (t_up - t0)
            what = "fig1: push to balance's success after the get-up"
        t_rise = t0 if ctrl is not None else next((e["t"] for e in r.events if e["event"] == "activate" and
                                                    e["controller"] in ("rollover", "prone-to-standing")), None)
        g = _getup_figures(r, label, ctrl or "", t_rise if t_rise is not None else 0.0)
        out.append(Figure("getup", what, dt, "s", "4.1 +- 1.1 s (50-90 y); ~2-3 s young", SRC_GETUP, hi=limit_s,
                          note=_seq(r)))
        fl = g["flights"]
        out.append(Figure("getup", f"{label}: flight phases (count; longest s)", float(len(fl)), "",
                          "0 (people keep a support)", "issue 15 target", hi=0.0,
                          note=f"longest {max((d for _, d in fl), default=0.0):.2f} s" + (
                              f" at t {', '.join(f'{a:.2f}' for a, _ in fl)}" if fl else "")))
        out.append(Figure("getup", f"{label}: max trunk tilt on straight knees in the rise", g["stoop_deg"], "deg",
                          "trunk rises with the legs (no stoop)", "issue 15 target", hi=STOOP_TILT_DEG,
                          note=f"knees < {KNEE_STRAIGHT_DEG:g} deg, pelvis > 60 % of its final height"))
    return out


# --- walk ---------------------------------------------------------------------------------------------
def _walk_window(r):
    t_walk = _first(r.events, "activate", "walk")
    if t_walk is None:
        return None
    end = next((e for e in r.events if e["t"] > t_walk and (e["event"] in ("failure", "preempt") or (
        e["event"] == "activate" and e["controller"] != "walk"))), None)
    t_next = end["t"] if end is not None else float(r.trajectory["time"][-1])
    how = "run end" if end is None else f"{end['event']} {end['controller']}"
    return t_walk + WALK_SKIP_S, t_next, how


def walk_figures(r, height_m: float) -> dict:
    """The gait figures of the steady part of a run's ``walk`` (``None`` values if it never walked)."""
    from stuntman.sim.motion_metrics import (CONTACT_ON_BW, debounce, gait_figures, heading_of, pitch_deg,
                                             stance_peaks)

    w = _walk_window(r)
    if w is None or w[1] - w[0] < 1.0:
        return {}
    t = r.trajectory["time"]
    ch, names, F = _char(r)
    win = (t >= w[0]) & (t <= w[1])
    com = r.trajectory[f"com_{ch.name}"][win]
    tw = t[win]
    h = heading_of(com[0], com[-1])
    speed = float(np.linalg.norm(com[-1, :2] - com[0, :2]) / (tw[-1] - tw[0]))
    kin = _kin(r, ["torso", "foot_l", "foot_r"])
    p = ch.name + "/"
    on_l, on_r = F[win, names.index("foot_l")] > CONTACT_ON_BW, F[win, names.index("foot_r")] > CONTACT_ON_BW
    gf = gait_figures(tw, on_l, on_r, kin[p + "foot_l"]["pos"][win], kin[p + "foot_r"]["pos"][win],
                      np.array([*h, 0.0]))
    planar = bool(ch.info.planar)
    return {"speed": speed, **gf, "step_width_m": None if planar else gf["step_width_m"],
            "trunk_pitch_deg": float(np.mean(pitch_deg(kin[p + "torso"]["z"][win], h))),
            "peak_foot_bw": float(F[win][:, [names.index("foot_l"), names.index("foot_r")]].max()),
            "step_peak_bw": float(np.mean(np.concatenate([
                stance_peaks(tw, debounce(tw, on), F[win, names.index(f"foot_{s}")])
                for on, s in ((on_l, "l"), (on_r, "r"))]))),
            "height_m": height_m, "window": w}


def section_walk(body: dict) -> list[Figure]:
    out: list[Figure] = []
    h_m = float(body.get("height", DEFAULT_HEIGHT_M))
    for label in ("walk-3d", "terminator"):
        r = _run(label, body)
        f = walk_figures(r, h_m)
        tag = "walk-3d" if label == "walk-3d" else "2D walk (terminator)"
        if not f:
            out.append(Figure("walk", f"{tag}: walked", None, "", "-", SRC_WALK, lo=1.0, note="no steady walk"))
            continue
        ln = f["step_length_m"]
        out += [
            Figure("walk", f"{tag}: speed", f["speed"], "m/s", "1.2-1.4", SRC_WALK, lo=1.2, hi=1.4,
                   note=f"window {f['window'][0]:.1f}-{f['window'][1]:.1f} s (to {f['window'][2]}), "
                        f"{f['steps']} steps"),
            Figure("walk", f"{tag}: cadence", f["cadence_steps_s"], "steps/s", "1.8-2.0", SRC_WALK, lo=1.7, hi=2.1),
            Figure("walk", f"{tag}: step length / height", None if ln is None else ln / h_m, "",
                   "0.41", SRC_WALK, lo=0.41 * 0.85, hi=0.41 * 1.15,
                   note="" if ln is None else f"{ln:.2f} m"),
            Figure("walk", f"{tag}: double support", None if f["double_support"] is None else
                   100 * f["double_support"], "%", "20-25 %", SRC_WALK, lo=12.0),
            Figure("walk", f"{tag}: mean trunk pitch (+ fwd)", f["trunk_pitch_deg"], "deg", "within ~5", SRC_WALK,
                   lo=-6.0, hi=6.0),
            Figure("walk", f"{tag}: peak foot force, mean over stances", f["step_peak_bw"], "BW", "1.1-1.3",
                   SRC_WALK, hi=1.5, note="loads audit: contact-sensor force magnitude, 10 ms average"),
            Figure("walk", f"{tag}: peak foot force, largest", f["peak_foot_bw"], "BW", "1.1-1.3", SRC_WALK, hi=1.5),
        ]
        if f["step_width_m"] is not None:
            out.insert(len(out) - 4, Figure("walk", f"{tag}: step width", f["step_width_m"], "m", "0.08-0.12",
                                            SRC_WALK, hi=0.15))
    return out


# --- lean and release ---------------------------------------------------------------------------------
def _lean_ok(job) -> bool:
    direction, angle, seed, body = job
    import stuntman
    import step3d_table as T
    import stuntman.controllers.stepping.protective_step as S

    if direction == "forward":
        sc = T.tilt_scenario(pitch_deg=angle, pose=S.lean_pose_deg(angle, S.ProtectiveStep.default_params()))
    elif direction == "backward":
        sc = T.tilt_scenario(pitch_deg=-angle)
    else:
        sc = T.tilt_scenario(roll_deg=angle)
    r = stuntman.run(sc, seed=seed, write=False, params=body or None)
    return T._ok(r)


def largest_recovered(results: dict[float, int], need: int) -> float:
    """The largest angle recovered in at least ``need`` seeds, all smaller tested angles too (0 if none)."""
    best = 0.0
    for a in sorted(results):
        if results[a] < need:
            break
        best = a
    return best


def section_lean(body: dict, seeds: list[int]) -> list[Figure]:
    import stuntman.controllers.stepping.protective_step as S

    need = max(1, math.ceil(len(seeds) * 5 / 6))
    out: list[Figure] = []
    for direction, angles in LEANS_DEG.items():
        res = {a: sum(_lean_ok((direction, float(a), sd, body)) for sd in seeds) for a in angles}
        best = largest_recovered(res, need)
        lo = 20.0 if direction == "forward" else 15.0
        note = "; ".join(f"{a}: {k}/{len(seeds)}" for a, k in res.items())
        if direction == "forward":
            note += f"; > {S.MAX_LEAN_DEG:g} deg cannot be set up (ankle range)"
        anchor = "32.5 young / 23.9 old" if direction == "forward" else "~ forward / 1.22"
        out.append(Figure("lean", f"largest {direction} lean recovered ({need}/{len(seeds)} seeds)", best, "deg",
                          anchor, SRC_LEAN, lo=lo, note=note))
    return out


# --- falls and stunts ---------------------------------------------------------------------------------
def fall_figures(r, t_from: float) -> dict:
    """Hand impact speed (the first hand to touch after ``t_from``), peak hand force, head impacts."""
    from stuntman.sim.motion_metrics import CONTACT_ON_BW, speed_before

    t = r.trajectory["time"]
    ch, names, F = _char(r)
    hands = [names.index("hand_l"), names.index("hand_r")]
    after = t >= t_from
    kin = _kin(r, ["hand_l", "hand_r"])
    speed, first = None, None
    for k, side in zip(hands, ("l", "r")):
        idx = np.flatnonzero(after & (F[:, k] > CONTACT_ON_BW))
        if len(idx) and (first is None or idx[0] < first):
            first = int(idx[0])
            speed = speed_before(t, kin[f"{ch.name}/hand_{side}"]["pos"], first)
    L = r.summary["characters"][ch.name]["audit"]["loads"]
    hits = L["head_impacts"]
    arms = hands + [names.index("forearm_l"), names.index("forearm_r")]
    return {"hand_speed": speed, "hand_bw": float(F[after][:, hands].max(initial=0.0)),
            "arm_bw": float(F[after][:, arms].max(initial=0.0)),
            "head_g": max((h["peak_g"] for h in hits), default=0.0),
            "hic": max((h["hic15"] for h in hits), default=0.0), "head_hits": len(hits)}


def _fall_job(job):
    deg, body = job
    from stuntman.scenarios.falls import PUSH_TIME_S

    r = _run("falls", body, params={"direction": str(deg)})
    return deg, fall_figures(r, PUSH_TIME_S), r.sequence()


def section_falls(body: dict) -> list[Figure]:
    from stuntman.scenarios.falls import REPORT_DIRECTIONS_DEG
    from stuntman.sim.loads import TOLERANCES

    w_n = G * float(body.get("mass", DEFAULT_MASS_KG))
    wrist_bw = TOLERANCES["wrist_force"].limit / w_n
    rows = [_fall_job((deg, body)) for deg in REPORT_DIRECTIONS_DEG]
    out: list[Figure] = []
    for deg, f, seq in rows:
        out.append(Figure("falls", f"fall {deg} deg: hand impact speed", f["hand_speed"], "m/s",
                          "no anchor in shared/reference (issue: 4.2 measured)", "none",
                          note=" -> ".join(seq[:7])))
        out.append(Figure("falls", f"fall {deg} deg: peak hand force", f["hand_bw"], "BW",
                          f"wrist fracture ~2-4 kN = {wrist_bw:.1f}-{2 * wrist_bw:.1f} BW", SRC_TOL, hi=wrist_bw,
                          note=f"hands or forearms {f['arm_bw']:.2f} BW"))
        out.append(Figure("falls", f"fall {deg} deg: head peak g / HIC15", f["head_g"], "g",
                          f"<= {TOLERANCES['head_peak_acceleration'].limit:g} g, HIC <= "
                          f"{TOLERANCES['head_hic15'].limit:g}", SRC_TOL,
                          hi=TOLERANCES["head_peak_acceleration"].limit,
                          note=f"{f['head_hits']} head impacts, HIC15 {f['hic']:.0f}"))
    return out


def section_stunts(body: dict) -> list[Figure]:
    from stuntman.sim.loads import TOLERANCES

    out: list[Figure] = []
    for label in ("kip", "stairs-dive"):
        r = _run(label, body)
        L = r.summary["characters"]["c0"]["audit"]["loads"]
        neck = L["neck"]
        ratio = L["joint_stop_ratio_to_strength"]
        stop_x = max(ratio.get(j, 0.0) for j in ("neck_flexion", "head_flexion"))
        seq = _seq(r)
        for key, tol in (("flexion_moment_nm", "neck_flexion_moment"), ("extension_moment_nm", "neck_extension_moment"),
                         ("compression_n", "neck_compression")):
            T = TOLERANCES[tol]
            out.append(Figure("stunts", f"{label}: neck {key.rsplit('_', 1)[0].replace('_', ' ')}", float(neck[key]),
                              T.unit, f"<= {T.limit:g} {T.unit}", SRC_TOL, hi=T.limit,
                              note=f"neck stop {stop_x:.1f}x strength; {seq}" if key.startswith("flex") else ""))
        hits = L["head_impacts"]
        out.append(Figure("stunts", f"{label}: head peak g", max((h["peak_g"] for h in hits), default=0.0), "g",
                          f"<= {TOLERANCES['head_peak_acceleration'].limit:g} g", SRC_TOL,
                          hi=TOLERANCES["head_peak_acceleration"].limit))
    return out


# --- output -------------------------------------------------------------------------------------------
def _num(v: float) -> str:
    return f"{v:.3g}" if abs(v) < 1000 else f"{v:.0f}"


def _fmt(v) -> str:
    if v is None:
        return "n/a"
    return f"{v:.3g}" if abs(v) < 100 else f"{v:.0f}"


def _job(job):
    section, body_name, lean_seeds = job
    body = BODIES[body_name]
    t0 = time.process_time()
    if section == "getup":
        figs = section_getup(body)
    elif section == "walk":
        figs = section_walk(body)
    elif section == "lean":
        figs = section_lean(body, lean_seeds)
    elif section == "falls":
        figs = section_falls(body)
    else:
        figs = section_stunts(body)
    return section, body_name, figs, time.process_time() - t0


def markdown(results: list[tuple[str, str, list[Figure]]]) -> str:
    lines = ["| body | section | figure | value | unit | human anchor | target | verdict | notes |",
             "|---|---|---|---|---|---|---|---|---|"]
    sources = {}
    for section, body, figs in results:
        for f in figs:
            sources.setdefault(f.source, len(sources) + 1)
            lines.append(f"| {body} | {section} | {f.name} | {_fmt(f.value)} | {f.unit} | {f.anchor} "
                         f"[{sources[f.source]}] | {f.target()} | {f.verdict(body)} | {f.note} |")
    lines.append("")
    lines += [f"[{k}] {s}" for s, k in sources.items()]
    b = "; ".join(f"{k}: {v.get('height', DEFAULT_HEIGHT_M):.2f} m, {v.get('mass', DEFAULT_MASS_KG):g} kg, "
                  f"{v.get('sex', 'male')}" for k, v in BODIES.items())
    lines.append("")
    lines.append(f"Bodies: {b}. Seed 0 unless stated. Generated by benchmarks/motion_quality.py.")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sections", nargs="*", default=list(SECTIONS), choices=SECTIONS)
    ap.add_argument("--bodies", nargs="*", default=list(BODIES), choices=list(BODIES))
    ap.add_argument("--lean-seeds", type=int, nargs="*", default=[0, 1, 2, 3, 4, 5])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--md", type=Path, default=None, help="also write the table as Markdown here")
    a = ap.parse_args(argv)
    if a.md is not None and a.md.exists():
        print(f"error: {a.md} exists; not overwriting (remove it or name another file)", file=sys.stderr)
        return 2
    jobs = [(s, b, a.lean_seeds) for b in a.bodies for s in a.sections]
    t0 = time.time()
    results = []
    with ProcessPoolExecutor(a.workers) as ex:
        for section, body, figs, cpu in ex.map(_job, jobs):
            results.append((section, body, figs))
            print(f"\n== {section} / {body} ({cpu:.0f} s CPU)", flush=True)
            for f in figs:
                print(f"  {f.name:<58} {_fmt(f.value):>7} {f.unit:<8} human {f.anchor:<36} target "
                      f"{f.target():<10} {f.verdict(body):<5} {f.note}", flush=True)
    print(f"\nwall {time.time() - t0:.0f} s")
    if a.md is not None:
        a.md.write_text(markdown(results))
        print(f"wrote {a.md}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
