"""Lean-and-release on the 3D skeleton: the largest lean recovered per direction, beside the human anchors.

    .venv/bin/python benchmarks/lean_release.py [--seeds 0 1 2 3 4 5] [--ankle-rom weight-bearing]
        [--forward 8 10 12 ...] [--backward ...] [--sideways ...] [--set field=value ...] [--workers 1]

The setup of benchmarks/step3d_table.py (``tilt_scenario``): the stand pose, the whole body tilted about the
ankles over levelled soles (forward: the ankles dorsiflexed by the lean, ``lean_pose_deg``; backward: pitch
-L; sideways: roll +L, to the right, or with ``--side-setup flat`` the legs a parallelogram and both feet flat,
``flat_side_pose_deg``), released at t = 0 to the pool balance, protective-step, fall, default for
5 s. Recovered: standing at the end with balance active and a clean audit. The largest angle recovered is the
largest one reached in at least 5 of 6 seeds (``ceil(5/6 n)``) with every smaller tested angle recovered too
(issue 15 item 4: forward at least 20 deg, backward and sideways at least 15). ``--ankle-rom`` picks the body's
ankle dorsiflexion stop (``characters.joints.ANKLE_DORSIFLEXION_STOP_DEG``; with "active", 20 deg, a forward
lean beyond 15 deg cannot be set up and is reported as such). ``--set`` overrides protective-step params
fields for an experiment (JSON values; the shipped params otherwise). Also printed: the steps taken (the
protective step's touch-downs, from its events) in the recovered runs.

Human anchors: Thelen et al. 1997 (one step: young adults 32.5 deg forward, older adults 23.9); forward
leans about 22 % larger than backward or sideways ones (Carbonneau and Smeesters 2014).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # step3d_table: the lean-and-release setup

ANGLES_DEG = {"forward": (6, 8, 10, 12, 15, 18, 20, 22, 25), "backward": (6, 8, 10, 12, 15, 18, 20),
              "sideways": (2, 4, 6, 8, 10, 12, 15)}
TARGET_DEG = {"forward": 20.0, "backward": 15.0, "sideways": 15.0}
ANCHOR = {"forward": "32.5 young / 23.9 old (Thelen 1997)", "backward": "~ forward / 1.22 (Carbonneau 2014)",
          "sideways": "~ forward / 1.22 (Carbonneau 2014)"}


def _overrides(sets: list[str]) -> dict:
    out = {}
    for s in sets:
        k, _, v = s.partition("=")
        out[k] = json.loads(v)
    return out


def _job(job) -> tuple[bool, int]:
    """One lean run: (recovered, touch-downs of the protective step)."""
    direction, angle, seed, ankle_rom, overrides = job[:5]
    side_setup = job[5] if len(job) > 5 else "roll"
    import step3d_table as T

    import stuntman
    import stuntman.controllers.stepping.protective_step as S
    from stuntman.scenarios.base import Scenario
    from stuntman.sim.world import CharacterConfig

    import stuntman.control.params as CP
    old = getattr(CP, "_lean_release_old", CP.load_default)  # the shipped loader (a job may have replaced it)
    CP._lean_release_old = old
    CP.load_default = old
    if overrides:
        p = S.ProtectiveStepParams.from_dict(overrides, base=old(S.ProtectiveStep))
        CP.load_default = lambda c: p if c is S.ProtectiveStep else old(c)
    params = S.ProtectiveStep.default_params()
    if direction == "forward":
        kw = dict(pitch_deg=angle, pose=S.lean_pose_deg(angle, params, ankle_rom))
    elif direction == "backward":
        kw = dict(pitch_deg=-angle)
    elif side_setup == "roll":
        kw = dict(roll_deg=angle)
    else:
        kw = dict(pose=flat_side_pose_deg(angle))
    cfg = CharacterConfig("skeleton3d", "c0", ankle_rom=ankle_rom, **kw)
    sc = Scenario(name="ps-lean", description="lean and release", characters=[cfg], duration_s=5.0,
                  pools={"c0": T.POOL}, script=[])
    r = stuntman.run(sc, seed=seed, write=False)
    return T._ok(r), _steps(r)


def flat_side_pose_deg(angle_deg: float) -> dict[str, float]:
    """A sideways lean to the right over two flat feet: the stand pose with the legs a parallelogram (left hip
    abducted, right hip adducted by the angle; the world levels the soles with the ankles) and the trunk bent to
    the right by it at the waist. (Rolling the whole body, the ``roll`` setup, lifts the uphill foot: about
    3 mm per degree, 25 mm at 8 deg.) The COM's lean about the ankles' midpoint comes out a little smaller than
    the angle (``side_lean_deg``)."""
    from stuntman.characters.poses import STAND_DEG

    pose = dict(STAND_DEG)
    pose.update({"hip_abduction_l": angle_deg, "hip_abduction_r": -angle_deg, "waist_lateral": -angle_deg})
    return pose


def side_lean_deg(angle_deg: float, ankle_rom: str) -> float:
    """The COM's lean to the right about the ankles' midpoint (deg) in the ``flat`` sideways setup."""
    import math

    import mujoco
    import numpy as np

    from stuntman.sim.world import CharacterConfig, World

    w = World([CharacterConfig("skeleton3d", "c0", pose=flat_side_pose_deg(angle_deg), ankle_rom=ankle_rom)])
    w.reset(np.random.default_rng(0))
    ch, m, d = w.characters[0], w.model, w.data
    mujoco.mj_forward(m, d)
    com = d.subtree_com[ch.root_body]
    mid = 0.5 * sum(d.xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"c0/foot_{k}")] for k in "lr")
    return math.degrees(math.atan2(mid[1] - com[1], com[2] - mid[2]))


def _steps(r) -> int:
    """Foot touch-downs after a swing (the loads audit's 100 Hz foot forces; a lift under ``SWING_MIN_S`` is a
    bounce): the steps taken."""
    import numpy as np

    from stuntman.sim.motion_metrics import CONTACT_ON_BW, debounce, touchdowns

    ch = r.world.characters[0]
    names, F = list(ch.body_names), np.asarray(r.loads[f"force_bw_{ch.name}"])
    t = np.asarray(r.trajectory["time"], float)[:len(F)]
    return int(sum(len(touchdowns(t, debounce(t, F[:, names.index(f"foot_{k}")] > CONTACT_ON_BW))) for k in "lr"))


def largest(res: dict[float, int], need: int) -> float:
    """The largest angle recovered in at least ``need`` seeds, every smaller tested angle too (motion_quality's
    rule, so the two benchmarks report the same figure)."""
    from motion_quality import largest_recovered  # benchmarks/, beside this script

    return largest_recovered(res, need)


def main(argv=None) -> int:
    import stuntman.controllers.stepping.protective_step as S
    from stuntman.characters.joints import ANKLE_ROMS, DEFAULT_ANKLE_ROM

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="*", default=[0, 1, 2, 3, 4, 5])
    ap.add_argument("--ankle-rom", default=DEFAULT_ANKLE_ROM, choices=ANKLE_ROMS)
    for d, angles in ANGLES_DEG.items():
        ap.add_argument(f"--{d}", type=float, nargs="*", default=list(angles))
    ap.add_argument("--set", nargs="*", default=[], help="protective-step params overrides, field=JSON")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--side-setup", choices=("roll", "flat"), default="roll",
                    help="sideways lean: roll the whole body (the uphill foot lifts) or legs as a parallelogram, "
                         "both feet flat (flat_side_pose_deg)")
    a = ap.parse_args(argv)
    overrides = _overrides(a.set)
    top = S.max_lean_deg(S.ProtectiveStep.default_params(), a.ankle_rom)
    need = max(1, math.ceil(len(a.seeds) * 5 / 6))
    t0 = time.time()
    print(f"ankle_rom {a.ankle_rom} (forward leans up to {top:g} deg can be set up); overrides {overrides or 'none'}")
    with ProcessPoolExecutor(a.workers) as ex:
        for d in ANGLES_DEG:
            angles = [x for x in getattr(a, d) if d != "forward" or x <= top]
            jobs = [(d, float(x), sd, a.ankle_rom, overrides, a.side_setup) for x in angles for sd in a.seeds]
            out = list(ex.map(_job, jobs))
            res, note = {}, []
            for i, x in enumerate(angles):
                rows = out[i * len(a.seeds):(i + 1) * len(a.seeds)]
                res[x] = sum(ok for ok, _ in rows)
                steps = sorted({n for ok, n in rows if ok})
                note.append(f"{x:g}: {res[x]}/{len(a.seeds)}" + (f" (steps {','.join(map(str, steps))})" if steps else ""))
            best = largest(res, need)
            if d == "sideways" and a.side_setup == "flat":
                note.append("COM lean about the ankles: " + ", ".join(
                    f"{x:g} -> {side_lean_deg(x, a.ankle_rom):.1f}" for x in angles))
            verdict = "ok" if best >= TARGET_DEG[d] else "short"
            print(f"{d:<9} largest recovered ({need}/{len(a.seeds)} seeds) {best:>5g} deg   human "
                  f"{ANCHOR[d]:<36} target >= {TARGET_DEG[d]:g}  {verdict}   {'; '.join(note)}", flush=True)
    print(f"wall {time.time() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
