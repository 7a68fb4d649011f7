"""Trace protective-step during one lean-and-release run (issue 15 item 4): every ``--every`` s its phase,
steps, the COM, capture point and ankles (heading frame x/y), foot contacts and the capture margin.

    python tools/probes/lean_trace.py forward 10 --seed 0 [--ankle-rom weight-bearing] [--set field=JSON ...]
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("direction", choices=("forward", "backward", "sideways"))
    ap.add_argument("angle", type=float)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--ankle-rom", default="active")
    ap.add_argument("--every", type=float, default=0.05)
    ap.add_argument("--set", nargs="*", default=[])
    ap.add_argument("--side-setup", default="roll")
    a = ap.parse_args()
    import lean_release as LR

    import stuntman.controllers.stepping.protective_step as S
    orig = S.ProtectiveStep.step
    last = [-1.0]

    qi = []

    def traced(self, s):
        if not qi:
            qi.extend(s.info.hinges.index(n) for n in ("hip_flexion_r", "knee_flexion_r", "ankle_dorsiflexion_r",
                                                        "hip_flexion_l", "knee_flexion_l", "ankle_dorsiflexion_l"))
        cmd = orig(self, s)
        if s.t - last[0] >= a.every - 1e-9:
            last[0] = s.t
            f = lambda v: f"{float(v[0]):+.3f},{float(v[1]):+.3f}"  # noqa: E731
            print(f"t={s.t:.2f} {self.phase:<5} steps={self.steps} sw={self.swing} com={f(s.com)} "
                  f"v={f(s.com_vel)} cp={f(s.capture_point)} aL={f(s.ankle_pos['l'])} aR={f(s.ankle_pos['r'])} "
                  f"zL={float(s.ankle_pos['l'][2]):.3f} zR={float(s.ankle_pos['r'][2]):.3f} "
                  f"fc={int(s.foot_contact['l'])}{int(s.foot_contact['r'])} margin={s.capture_margin:+.3f} "
                  f"tilt={math.degrees(s.trunk_tilt):.1f} pz={s.pelvis_height:.3f} "
                  f"q={' '.join(f'{math.degrees(s.q[i]):.0f}' for i in qi)}", flush=True)
        return cmd

    S.ProtectiveStep.step = traced
    ok, steps = LR._job((a.direction, a.angle, a.seed, a.ankle_rom, LR._overrides(a.set), a.side_setup))
    print(json.dumps({"recovered": ok, "steps": steps}))


if __name__ == "__main__":
    main()
