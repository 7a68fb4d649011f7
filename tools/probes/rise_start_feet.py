"""Where ``rise``'s nominal start leaves bodies of each height (issue 14 probe): the feet and the COM at hand-over.

usage: python tools/probes/rise_start_feet.py [--controller rise|lean-forward] [HEIGHT ...]
For each sex and height (BMI 23, no push, no target offsets) prints the left ankle's height and x at hand-over
(flat feet: about 0.07 m), the COM ahead of the ankles, the COM speed, and rise's label. The start is fixed
(chair at x -0.35 m, seat 0.45 m, ``lean_start_deg``): a body too short for the seat sits on its toes with the
COM over the forefoot and is already tipping forward when rise takes over.
"""

from __future__ import annotations

import sys

import numpy as np

from stuntman.learn.episode import PerturbationBounds, PerturbedStart


def main() -> None:
    args = sys.argv[1:]
    name = "rise"
    if args[:1] == ["--controller"]:
        name, args = args[1], args[2:]
    heights = [float(h) for h in args] or [1.55, 1.60, 1.65, 1.70, 1.74, 1.80, 1.90]
    for sex in ("male", "female"):
        for h in heights:
            st = PerturbedStart(name, "terminator2d", np.random.default_rng(0), PerturbationBounds(0.0, 0.3, 0.0),
                                body={"height_m": h, "mass_kg": 23.0 * h * h, "sex": sex})
            s = st.s
            az, ax = float(s.ankle_pos["l"][2]), float(s.ankle_pos["l"][0])
            ahead, v = float(s.com[0] - s.ankle_mid[0]), s.com_speed
            ep = st.finish()
            print(f"{sex:6s} h={h:.2f} hand-over: ankle z {az:.3f} x {ax:+.3f}, COM {ahead:+.3f} m ahead of the "
                  f"ankles, |v| {v:.2f} m/s -> {name} {ep.label:+d} ({ep.reason})")


if __name__ == "__main__":
    main()
