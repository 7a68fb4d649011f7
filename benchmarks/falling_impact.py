"""Impact measures of a fall, from a run's record (controllers/falling/planar.py's fall/dive vs. a passive body).

For each recorded sample (100 Hz) the state is replayed into a scratch ``MjData`` (the run's own data is
not touched) to find which collision geoms touch the world, and the head's vertical velocity. Reported:
the first ground-contact time of each body group, the head's peak downward speed in the 0.1 s before its
first contact (impact speed), and the peak upward acceleration of the head (deceleration at impact).

    .venv/bin/python benchmarks/falling_impact.py            # fall vs. default, forward and back
"""

from __future__ import annotations

import sys

import mujoco
import numpy as np

GROUPS = {"hand": ("hand",), "forearm": ("forearm",), "upper_arm": ("upper_arm",), "head": ("head", "neck"),
          "trunk": ("chest", "abdomen"), "pelvis": ("pelvis",), "knee": ("thigh", "shank")}
IMPACT_WINDOW_S = 0.1


def impact_measures(r, character: str = "c0", t_from: float = 0.0) -> dict:
    """First contact time per body group, head impact speed and peak head deceleration of a run."""
    m = r.world.model
    d = mujoco.MjData(m)
    prefix = character + "/"
    geom_group = {}
    for g in range(m.ngeom):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
        if not name.startswith(prefix):
            continue
        for grp, keys in GROUPS.items():
            if any(name[len(prefix):].startswith(k) for k in keys):
                geom_group[g] = grp
                break
    head = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, prefix + "head")
    tr = r.trajectory
    times, first = tr["time"], {}
    vz = np.zeros(len(times))
    vel = np.zeros(6)
    for i, t in enumerate(times):
        d.qpos[:] = tr["qpos"][i]
        d.qvel[:] = tr["qvel"][i]
        mujoco.mj_forward(m, d)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, head, vel, 0)
        vz[i] = vel[5]
        if t < t_from:
            continue
        for c in d.contact[:d.ncon] if d.ncon else []:
            for g, other in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
                grp = geom_group.get(int(g))
                if grp is not None and int(other) not in geom_group:
                    first.setdefault(grp, float(t))
    t_head = first.get("head", first.get("trunk", times[-1]))
    win = (times >= t_head - IMPACT_WINDOW_S) & (times <= t_head + 0.02) & (times >= t_from)
    acc = np.diff(vz) / np.diff(times)
    after = times[1:] >= t_from
    return {"first_contact": dict(sorted(first.items(), key=lambda kv: kv[1])),
            "head_impact_speed": float(-vz[win].min()) if win.any() else float("nan"),
            "head_peak_down_speed": float(-vz[times >= t_from].min()),
            "head_peak_decel": float(acc[after].max()) if after.any() else float("nan")}


def main(argv=()) -> None:
    import stuntman
    from stuntman.scenarios.base import Scenario
    from stuntman.sim.world import CharacterConfig

    mag = float(argv[0]) if argv else 500.0
    for direction in ("forward", "back"):
        for pool in (["balance", "fall", "default"], ["balance", "default"]):
            for seed in (0, 1, 2):
                sc = Scenario(name="fall-probe", description="probe",
                              characters=[CharacterConfig("terminator2d", "c0")], duration_s=5.0,
                              pools={"c0": pool}, script=[f"2.0 push {mag:g} {direction} 0.2"])
                r = stuntman.run(sc, seed=seed, write=False)
                f = r.summary["characters"]["c0"]["final"]
                mm = impact_measures(r, t_from=2.0)
                print(f"{direction:7s} {'+'.join(pool):22s} seed {seed}: seq {r.sequence()} "
                      f"lying {f['lying']} {f['orientation']} | first {list(mm['first_contact'])[:4]} "
                      f"| head v_imp {mm['head_impact_speed']:.2f} m/s peak {mm['head_peak_down_speed']:.2f} "
                      f"decel {mm['head_peak_decel']:.0f} m/s2 | audit {r.summary['characters']['c0']['audit']['clean']}")


if __name__ == "__main__":
    main(sys.argv[1:])
