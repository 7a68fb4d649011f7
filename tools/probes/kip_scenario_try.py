"""The ``kip`` (or another) scenario over seeds with ``kip`` params overrides (issue 13/15 probe): per seed
whether it ended in ``balance``, the wrist (hand contact) peak, the neck-flexion stop moment and the
exceedances. Candidates reach the scenario's controllers by patching ``control.params.load_default``.

usage: python tools/probes/kip_scenario_try.py SCENARIO SEEDS... [--vary] [PATH=VALUE ...]
"""

from __future__ import annotations

import sys

import stuntman
import stuntman.control.params as params_mod
from stuntman.control.params import set_path
from stuntman.controllers.stunts.kip import Kip
from stuntman.controllers.stunts.plunge_and_roll import PlungeAndRoll


def main() -> None:
    args = sys.argv[1:]
    scn = args[0]
    seeds = [int(a) for a in args[1:] if a.isdigit()]
    over = [a.split("=", 1) for a in args[1:] if "=" in a]
    orig = params_mod.load_default
    cls = PlungeAndRoll if scn == "stairs-dive" else Kip
    p = orig(cls)
    for k, v in over:
        p = set_path(p, k, v == "true" if v in ("true", "false") else float(v))
    params_mod.load_default = lambda c: p if c is cls else orig(c)
    ok = 0
    for sd in seeds:
        r = stuntman.run(scn, seed=sd, write=False)
        ch = r.summary["characters"]["c0"]
        L = ch["audit"]["loads"]
        cp = L["contact_peak_bw"]
        seq = ch["sequence"]
        good = seq[-1] == "balance" if scn == "kip" else seq[-1] in ("default",) and "plunge-and-roll" in seq
        ok += good
        w = max(cp.get(b, 0.0) for b in ("hand_l", "hand_r", "forearm_l", "forearm_r"))
        print(f"seed {sd} {'OK ' if good else 'BAD'} {'-'.join(seq)} wrist={w * ch['body']['mass_kg'] * 9.81:.0f}N "
              f"neck={L['neck']['flexion_moment_nm']:.0f} {[(e['where'], e['value'], e['t']) for e in L['exceedances']]}",
              flush=True)
    print(f"{ok}/{len(seeds)} {' '.join('='.join(o) for o in over)}")


if __name__ == "__main__":
    main()
