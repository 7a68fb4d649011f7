"""Trace one perturbed evaluate episode of a composite or plain controller with the active child's phase (issue 14).

usage: python tools/probes/k2s_trace.py CONTROLLER KIND HEIGHT MASS SEX [FRICTION] [SEED] [EVERY_S] [--set F=V ...]
Prints the active child and its phase, COM, pelvis height, trunk tilt, front/rear points and contacts.
``--set FIELD=VALUE`` overrides a KneelToStandParams field for this process (nothing is written).
"""

from __future__ import annotations

import json
import math
import sys

import numpy as np

from stuntman.learn.episode import PerturbationBounds, PerturbedStart


def main() -> None:
    argv = sys.argv[1:]
    sets = {}
    if "--set" in argv:
        k = argv.index("--set")
        for kv in argv[k + 1:]:
            f, v = kv.split("=", 1)
            v = json.loads(v)
            sets[f] = float(v) if isinstance(v, int) and not isinstance(v, bool) else v
        argv = argv[:k]
    if sets:
        import dataclasses

        from stuntman.controllers.getup import kneeling as K
        orig = K.KneelToStandLunge.default_params.__func__

        def patched(cls):
            return dataclasses.replace(orig(cls), **sets)
        K.KneelToStandLunge.default_params = classmethod(patched)
        old_init = K.KneelToStandLunge.__init__

        def init(self, info, params=None):
            old_init(self, info, params if params is not None else K.KneelToStandLunge.default_params())
        K.KneelToStandLunge.__init__ = init
    a = argv
    ctrl_name, kind, h, m, sex = a[0], a[1], float(a[2]), float(a[3]), a[4]
    mu = float(a[5]) if len(a) > 5 else None
    seed = int(a[6]) if len(a) > 6 else 0
    every = float(a[7]) if len(a) > 7 else 0.1
    ss = np.random.SeedSequence(seed).spawn(1)[0]
    st = PerturbedStart(ctrl_name, kind, np.random.default_rng(ss), PerturbationBounds(),
                        body={"height_m": h, "mass_kg": m, "sex": sex}, floor_friction=mu)
    last = [-1.0]

    def on_tick(ctrl, s):
        if s.t - last[0] < every - 1e-9:
            return
        last[0] = s.t
        cur = getattr(ctrl, "active", None) or ctrl
        ph = f"{cur.name}:{getattr(cur, 'phase', '')}"
        touch = ",".join(n for n, i in s.character.body_index.items() if s.body_contact[i])
        q = {n: math.degrees(s.q[i]) for n, i in getattr(cur, "ix", {}).items()} if hasattr(cur, "ix") else {}
        qs = " ".join(f"{n[:1]}{n.split('_')[-1]}={q[n]:5.0f}" for n in ("hip_flexion_l", "knee_flexion_l",
                                                                          "ankle_dorsiflexion_l", "hip_flexion_r",
                                                                          "knee_flexion_r") if n in q)
        pts = ""
        if hasattr(cur, "kin"):
            P = cur.kin.points(s)
            pts = " ".join(f"{k}=({P[k][0]:+.2f},{P[k][1]:.2f})" for k in ("hip", "knee_l", "knee_r") if k in P)
        print(f"t={s.t:5.2f} {ph:<30} {pts} v={s.com_speed:4.2f} pel={s.pelvis_height:4.2f} "
              f"tilt={math.degrees(s.trunk_tilt):5.1f} com=({s.com[0]:+.2f},{s.com[2]:.2f}) "
              f"aL=({s.ankle_pos['l'][0]:+.2f},{s.ankle_pos['l'][2]:.2f}) {qs} {touch}")

    ep = st.finish(on_tick)
    print(ep.label, ep.reason, f"t_end={ep.t_end:.2f}")


if __name__ == "__main__":
    main()
