"""The 3D ``kneel`` from its nominal start (prone) on chosen bodies: its phase timeline, the time from activation
to its post-condition (upright kneeling), whether the kneel is then held to the end of the run, and the state at each phase change (pelvis height, trunk tilt, the COM's
margin inside the knees' and feet's support, the contacts).

    python tools/probes/kneel3d_probe.py                                   # female 1.65 m / 60 kg, seed 0
    python tools/probes/kneel3d_probe.py --body female:1.55:50 male:1.74:73 --seeds 0 1 2
    python tools/probes/kneel3d_probe.py --vary 0-29 --female-only --quiet   # issue-14 drawn bodies

``--vary A-B`` draws the bodies of ``benchmarks/scenario_outcomes.py --vary`` seeds A..B (the same draw); the
floor friction of the draw is used too. The phase log is read from the controller after each tick (a probe-only
wrapper of ``step``).
"""

from __future__ import annotations

import argparse
import math

import numpy as np


def _range(spec: str) -> list[int]:
    a, _, b = spec.partition("-")
    return list(range(int(a), int(b or a) + 1))


def run(body: dict, seed: int, duration_s: float, quiet: bool) -> dict:
    import stuntman
    from stuntman.controllers.getup.common import contact_hull_margin
    from stuntman.controllers.getup.kneel_skeleton import KNEEL_SUPPORT, Kneel3D
    from stuntman.scenarios.base import Scenario

    log = []
    orig = Kneel3D.step

    def step(self, s):
        cmd = orig(self, s)
        if not log or log[-1][1] != self.phase:
            log.append((float(s.t), self.phase, float(s.pelvis_height), math.degrees(s.trunk_tilt),
                        contact_hull_margin(s, KNEEL_SUPPORT, s.com), sorted(s.contact_points)))
        return cmd

    Kneel3D.step = step
    try:
        sc = Scenario(name="probe-kneel3d", description="kneel from prone",
                      characters=[Kneel3D.nominal_start("skeleton3d").character], duration_s=duration_s,
                      pools={"c0": ["kneel", "default"]})
        r = stuntman.run(sc, seed=seed, write=False, params=body)
    finally:
        Kneel3D.step = orig
    ev = [e for e in r.events if e["controller"] == "kneel" and e["event"] in ("activate", "success", "failure")]
    t0 = next((e["t"] for e in ev if e["event"] == "activate"), None)
    ok = next((e["t"] for e in ev if e["event"] == "success"), None)
    fail = next((e for e in ev if e["event"] == "failure"), None)
    out = {"body": body, "seed": seed, "kneeling_s": None if ok is None or t0 is None else round(ok - t0, 2),
           "failure": fail["reason"] if fail else "", "sequence": r.sequence()}
    if not quiet:
        for t, ph, z, tilt, m, cps in log:
            print(f"  {t:6.2f} s {ph:<6} pelvis {z:.2f} m tilt {tilt:5.1f} deg margin {m:+.3f} m  {' '.join(cps)}")
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--body", nargs="*", default=["female:1.65:60"], help="sex:height_m:mass_kg")
    ap.add_argument("--vary", default=None, help="scenario_outcomes --vary seeds A-B instead of --body")
    ap.add_argument("--female-only", action="store_true")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--duration", type=float, default=12.0)
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args()
    bodies = []
    if a.vary:
        from stuntman.learn.variation import BodyFloorDistribution

        dist = BodyFloorDistribution()
        for sd in _range(a.vary):
            b = dist.sample(np.random.default_rng(np.random.SeedSequence([0x5CE0, sd])))  # scenario_outcomes' VARY_KEY
            if a.female_only and b.sex != "female":
                continue
            bodies.append({"height": f"{b.height_m:.4f}", "mass": f"{b.mass_kg:.3f}", "sex": b.sex,
                           "friction": f"{b.friction:.4f}"})
    else:
        for spec in a.body:
            sex, h, m = spec.split(":")
            bodies.append({"sex": sex, "height": h, "mass": m})
    n_ok, n_held, times = 0, 0, []
    for body in bodies:
        for seed in a.seeds:
            res = run(body, seed, a.duration, a.quiet)
            n_ok += res["kneeling_s"] is not None
            n_held += res["kneeling_s"] is not None and not res["failure"]
            if res["kneeling_s"] is not None:
                times.append(res["kneeling_s"])
            desc = " ".join(f"{k}={v}" for k, v in body.items())
            print(f"{desc} seed {seed}: kneeling after {res['kneeling_s']} s {res['failure'][:90]}")
    n = len(bodies) * len(a.seeds)
    med = f", median {float(np.median(times)):.2f} s" if times else ""
    print(f"kneeling: {n_ok}/{n}{med}; held to the end of the run ({a.duration:g} s): {n_held}/{n}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
