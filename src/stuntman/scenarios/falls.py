"""``falls``: the 3D skeleton is pushed over in a chosen direction and falls protectively.

Sequence: ``balance`` holds the stance; a large pelvis push drives the capture point out of the support
(balance reports failure); ``fall`` (controllers/falling/fall_skeleton.py) reacts to the direction of the fall, puts
the arms out (or sits back and tucks the chin when falling backward) and ends when the body lies at rest;
``default`` then holds the body on the ground.

``falls_report`` compares, for 8 push directions, the protective fall with a passive relaxed body (a pool
without ``fall``): which body parts touch the ground first, the head's downward speed and deceleration at
impact, and whether the hands or arms landed before the head and trunk. The measures are computed from the
run record only: the recorded states are replayed into a scratch ``MjData`` (``mj_forward`` on the run's
model) to find the contacts of each body with the environment; the run's own data is never touched.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from stuntman.scenarios.base import Scenario
from stuntman.sim.perturb import DIRECTIONS_DEG
from stuntman.sim.world import CharacterConfig

KIND = "skeleton3d"
PUSH_TIME_S = 2.0
PUSH_MAGNITUDE_N = 500.0  # 0.2 s on the pelvis: about 3x what balance absorbs forward, 5x backward
PUSH_DURATION_S = 0.2
DURATION_S = 6.0
POOL = ["balance", "fall", "default"]
PASSIVE_POOL = ["balance", "default"]
REPORT_DIRECTIONS_DEG = (0, 45, 90, 135, 180, 225, 270, 315)  # from the heading, 90 = to the left

# body groups for the impact measures (body names of the skeleton, without the character prefix)
GROUPS = {
    "hands": ("hand_l", "hand_r"),
    "arms": ("forearm_l", "forearm_r", "upper_arm_l", "upper_arm_r"),
    "head": ("head",),
    "trunk": ("torso", "pelvis"),
    "legs": ("thigh_l", "thigh_r", "shank_l", "shank_r"),
}
IMPACT_WINDOW_S = 0.1  # the head's impact speed: its peak downward speed in this window before touch-down
IMPACT_AFTER_S = 0.02
DECEL_WINDOW_S = 0.1  # peak deceleration: the largest upward head acceleration within this of touch-down
FORWARD_SIDEWAYS_MAX_DEG = 100.0  # |direction| up to this counts as a forward or sideways fall


def _direction_word(direction: str) -> str:
    return direction if direction.lower() in DIRECTIONS_DEG else f"{float(direction):g}"


def falls(direction: str = "forward") -> Scenario:
    """A 500 N, 0.2 s pelvis push at 2 s topples the 3D skeleton ``direction`` (forward, back, left,
    right or degrees from the heading, 90 = left); the pool is balance, fall and default."""
    word = _direction_word(direction)
    return Scenario(
        name="falls",
        description=f"skeleton3d is pushed over ({word}) and falls protectively onto its hands",
        characters=[CharacterConfig(kind=KIND, name="c0")],
        duration_s=DURATION_S,
        pools={"c0": list(POOL)},
        script=[f"{PUSH_TIME_S:g} push {PUSH_MAGNITUDE_N:g} {word} {PUSH_DURATION_S:g}"],
        expected_sequence={"c0": ["balance", "fall", "default"]},
    )


def _passive(direction: str) -> Scenario:
    sc = falls(direction)
    sc.name = "falls-passive"
    sc.description = f"skeleton3d is pushed over ({_direction_word(direction)}) and falls passively (no fall)"
    sc.pools = {"c0": list(PASSIVE_POOL)}
    sc.expected_sequence = {"c0": ["balance", "default"]}
    return sc


def impact_measures(r, character: str = "c0", t_from: float = PUSH_TIME_S) -> dict:
    """Impact measures of one run, from its record (states replayed into a scratch ``MjData``).

    Returns ``first_contact`` ({body name: first time it touches the environment after ``t_from``}),
    ``first_group`` (the same per body group), ``first_bodies`` (the body or bodies touching first),
    ``head_touched``, ``head_impact_speed`` (m/s, the head's peak downward speed in the
    ``IMPACT_WINDOW_S`` before the head, or if it never lands the trunk, first touches the ground),
    ``head_peak_down_speed`` (over the whole fall), ``head_peak_decel`` (m/s^2, the largest upward
    acceleration of the head within ``DECEL_WINDOW_S`` of that touch-down) and ``arms_first`` (hands or
    arms touched before both the head and the trunk)."""
    m = r.world.model
    d = mujoco.MjData(m)
    prefix = character + "/"
    body_of_geom: dict[int, str] = {}
    for g in range(m.ngeom):
        if m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0:
            continue
        bname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[g])) or ""
        if bname.startswith(prefix):
            body_of_geom[g] = bname[len(prefix):]
    head = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, prefix + "head")
    tr = r.trajectory
    times = np.asarray(tr["time"])
    n = len(times)
    vz = np.zeros(n)
    first: dict[str, float] = {}
    for i in range(n):
        d.qpos[:] = tr["qpos"][i]
        d.qvel[:] = tr["qvel"][i]
        mujoco.mj_forward(m, d)
        vz[i] = _body_vz(m, d, head)
        if times[i] < t_from:
            continue
        for c in d.contact[:d.ncon]:
            g1, g2 = int(c.geom1), int(c.geom2)
            for g, other in ((g1, g2), (g2, g1)):
                b = body_of_geom.get(g)
                if b is not None and other not in body_of_geom:
                    first.setdefault(b, float(times[i]))
    group_first = {}
    for grp, bodies in GROUPS.items():
        ts = [first[b] for b in bodies if b in first]
        if ts:
            group_first[grp] = min(ts)
    non_foot = {b: t for b, t in first.items() if not b.startswith("foot")}
    t0 = min(non_foot.values()) if non_foot else math.inf
    first_bodies = sorted(b for b, t in non_foot.items() if t <= t0 + 1e-9)
    head_touched = "head" in group_first
    t_hit = group_first.get("head", group_first.get("trunk", float(times[-1])))
    win = (times >= t_hit - IMPACT_WINDOW_S) & (times <= t_hit + IMPACT_AFTER_S) & (times >= t_from)
    acc = np.diff(vz) / np.maximum(np.diff(times), 1e-9)
    tacc = times[1:]
    awin = (tacc >= t_hit - DECEL_WINDOW_S) & (tacc <= t_hit + DECEL_WINDOW_S) & (tacc >= t_from)
    arm_t = min([group_first[g] for g in ("hands", "arms") if g in group_first], default=math.inf)
    arms_first = arm_t < group_first.get("head", math.inf) and arm_t < group_first.get("trunk", math.inf)
    after = times >= t_from
    return {
        "first_contact": dict(sorted(first.items(), key=lambda kv: kv[1])),
        "first_group": dict(sorted(group_first.items(), key=lambda kv: kv[1])),
        "first_bodies": first_bodies,
        "head_touched": head_touched,
        "head_impact_speed": float(max(0.0, -vz[win].min())) if win.any() else float("nan"),
        "head_peak_down_speed": float(max(0.0, -vz[after].min())) if after.any() else float("nan"),
        "head_peak_decel": float(acc[awin].max()) if awin.any() else float("nan"),
        "arms_first": bool(arms_first),
    }


def _body_vz(m, d, body: int) -> float:
    """World-frame vertical velocity of a body's centre of mass."""
    vel = np.zeros(6)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, body, vel, 0)
    return float(vel[5])


def falls_report(seeds=(0, 1, 2), directions=REPORT_DIRECTIONS_DEG) -> list[dict]:
    """One row per (direction, seed, pool): the protective fall (``fall`` in the pool) and the passive
    relaxed body (``balance`` and ``default`` only) after the same push. Each row holds the direction (deg
    from the heading), seed, ``mode`` ("fall" / "passive"), the controller sequence, whether the audit is
    clean, the final orientation and whether the body lies, and the ``impact_measures``."""
    import stuntman

    rows = []
    for deg in directions:
        for seed in seeds:
            for mode, make in (("fall", falls), ("passive", _passive)):
                r = stuntman.run(make(str(deg)), seed=seed, write=False)
                c0 = r.summary["characters"]["c0"]
                ev = [(e["event"], e["controller"]) for e in r.events]
                row = {"direction_deg": deg, "seed": seed, "mode": mode, "sequence": r.sequence(),
                       "fall_success": ("success", "fall") in ev, "audit_clean": bool(c0["audit"]["clean"]),
                       "status": r.status, "orientation": c0["final"]["orientation"],
                       "lying": c0["final"]["lying"]}
                row.update(impact_measures(r))
                rows.append(row)
    return rows


def summarize_report(rows: list[dict]) -> dict:
    """The issue's two aims: the share of forward and sideways falls (|direction| <=
    ``FORWARD_SIDEWAYS_MAX_DEG``) in which the hands or arms landed before the head and the trunk, and the
    mean head impact speed with ``fall`` against the passive body (and the reduction)."""
    def fwd_side(row):
        a = (row["direction_deg"] + 180.0) % 360.0 - 180.0
        return abs(a) <= FORWARD_SIDEWAYS_MAX_DEG

    out = {}
    for mode in ("fall", "passive"):
        rs = [r for r in rows if r["mode"] == mode]
        fs = [r for r in rs if fwd_side(r)]
        out[mode] = {
            "runs": len(rs),
            "arms_first_fwd_side": sum(r["arms_first"] for r in fs) / len(fs) if fs else math.nan,
            "head_touched": sum(r["head_touched"] for r in rs) / len(rs) if rs else math.nan,
            "mean_head_impact_speed": float(np.nanmean([r["head_impact_speed"] for r in rs])) if rs else math.nan,
            "mean_head_peak_decel": float(np.nanmean([r["head_peak_decel"] for r in rs])) if rs else math.nan,
        }
    f, p = out["fall"]["mean_head_impact_speed"], out["passive"]["mean_head_impact_speed"]
    out["head_speed_reduction"] = 1.0 - f / p if p and p > 0 else math.nan
    out["fall_success"] = (sum(r["fall_success"] for r in rows if r["mode"] == "fall")
                           / max(1, sum(1 for r in rows if r["mode"] == "fall")))
    return out
