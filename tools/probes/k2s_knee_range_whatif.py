"""What-if for issue 14 (probe only, nothing is written): kneel-to-stand-lunge with a larger knee-flexion range.

usage: python tools/probes/k2s_knee_range_whatif.py KNEE_MAX_DEG CONTROLLER TRIALS SEED SEXES [FIELD=VALUE ...]
Patches ``characters.joints.HINGES`` in this process (knee_flexion range 0..KNEE_MAX_DEG) and runs
``k2s_female_probe.py`` with the other arguments. With 140 (the table's value) the folded front leg of a female
body cannot pass under her hips (its pointed foot catches the floor under the body); with 155 and
``fold_knee_deg=155 folded_knee_deg=145`` it clears and a real half-kneel is reached (then the lean, tuned for
the caught-foot squat the male body rises from, stalls).
"""

import dataclasses
import runpy
import sys
from pathlib import Path

from stuntman.characters import joints as J


def main() -> None:
    kmax = float(sys.argv[1])
    J.HINGES = tuple(dataclasses.replace(h, range_deg=(h.range_deg[0], kmax)) if h.name == "knee_flexion" else h
                     for h in J.HINGES)
    sys.argv = ["k2s_female_probe.py"] + sys.argv[2:]
    runpy.run_path(str(Path(__file__).with_name("k2s_female_probe.py")), run_name="__main__")


if __name__ == "__main__":
    main()
