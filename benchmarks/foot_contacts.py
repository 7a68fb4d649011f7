"""Foot contact losses and penetration in ``walk-3d`` (contacts without bounce, issue 13 item 6).

    python benchmarks/foot_contacts.py [--seed 0] [--param NAME=VALUE ...]

The run is stepped one physics step at a time (the run loop's chunks are replaced by single steps; the
physics is the same) and after every step the contacts between the character's foot spheres and the
floor are read. Printed: while ``walk`` is active, how many times both feet lost all floor contact and
for how long (a walk always has a foot on the ground: each loss is a bounce); the deepest foot
penetration (``-contact.dist``) while walking and in quiet standing before the walk (body weight on two
feet); the contact parameters (solref / solimp) in use.
"""

from __future__ import annotations

import argparse

import mujoco
import numpy as np


def main() -> None:
    from stuntman.characters import build
    from stuntman.scenarios.runner import Session

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--param", action="append", default=[])
    ap.add_argument("--solref", type=float, nargs=2, default=None, help="try other contact solref (probe)")
    ap.add_argument("--solimp", type=float, nargs=5, default=None, help="try other contact solimp (probe)")
    a = ap.parse_args()
    from stuntman.sim import world as world_mod
    for mod in (build, world_mod):  # probe only: the contact parameters every geom is built with
        if a.solref:
            mod.CONTACT_SOLREF = tuple(a.solref)
        if a.solimp:
            mod.CONTACT_SOLIMP = tuple(a.solimp)
    params = dict(p.split("=", 1) for p in a.param)
    s = Session("walk-3d", seed=a.seed, write=False, params=params or None)
    m, d = s.m, s.d
    ch = s.world.characters[0]
    feet = set(int(g) for gs in ch.foot_geoms.values() for g in gs)
    floor = {g for g in range(m.ngeom) if m.geom_bodyid[g] == 0}
    rec = {"t": [], "n": [], "pen": []}

    def single_steps(n: int) -> None:
        for _ in range(n):
            mujoco.mj_step(m, d, 1)
            c = d.contact
            g1, g2 = c.geom1[:d.ncon], c.geom2[:d.ncon]
            mask = np.array([(int(x) in feet and int(y) in floor) or (int(y) in feet and int(x) in floor)
                             for x, y in zip(g1, g2)], bool)
            rec["t"].append(float(d.time))
            rec["n"].append(int(mask.sum()))
            rec["pen"].append(float(-c.dist[:d.ncon][mask].min()) if mask.any() else 0.0)

    s.loads.step = single_steps  # benchmark only: the same physics, observed every step
    active = []
    while s.tick():
        active.append((float(d.time), s.sups[0].active.name if s.sups[0].active else ""))
    s.finish()
    t, n, pen = (np.array(rec[k]) for k in ("t", "n", "pen"))
    act_t = np.array([x[0] for x in active])
    act_n = np.array([x[1] for x in active])
    walking = np.array([act_n[min(np.searchsorted(act_t, x), len(act_n) - 1)] == "walk" for x in t])
    lost = walking & (n == 0)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], lost.astype(int), [0]])))
    durs = (edges[1::2] - edges[::2]) * m.opt.timestep
    quiet = (t > 0.5) & (t < 1.0)
    sr, si = world_mod.FLOOR_CONTACTS[s.world.floor_contact] if not (a.solref or a.solimp) else (
        build.CONTACT_SOLREF, build.CONTACT_SOLIMP)
    print(f"floor contact {s.world.floor_contact!r}: solref {sr}, solimp {si}")
    print(f"walking {walking.sum() * m.opt.timestep:.1f} s: both feet lost all floor contact {len(durs)} times"
          + (f", {1000 * durs.min():.0f}-{1000 * durs.max():.0f} ms each (mean {1000 * durs.mean():.0f} ms)"
             if len(durs) else ""))
    print(f"deepest foot penetration: walking {1000 * pen[walking].max():.1f} mm, quiet standing "
          f"{1000 * pen[quiet].max():.2f} mm")
    print(f"sequence: {s.sups[0].sequence}")


if __name__ == "__main__":
    main()
