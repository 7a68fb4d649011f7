"""``kip``: the kip-up on the 3D skeleton (paper 6.2.1, Fig. 9).

One skeleton3d lies on its back at rest. ``default`` holds it there (soft servos) until the command ``kip`` at
``KIP_AT_S``; then ``kip`` rocks back onto the shoulders with the arms pressing down beside the hips, kicks the
hips forward and up, tucks in the flight with the feet placed under the COM by capture-point feedback, lands on
the feet in a deep crouch, rises under closed-loop COM control and hands over to ``balance``. Expected sequence:
default -> kip -> balance (a stunt: in the trials where the landing does not hold, kip reports failure and
``default`` takes the body back). The seed varies the initial posture and shifts the command by up to
``COMMAND_JITTER_S``.
"""

from __future__ import annotations

from stuntman.controllers.getup.rollover import supine_config
from stuntman.scenarios.base import Scenario

POOL = ["balance", "kip", "default"]
SEQUENCE = ["default", "kip", "balance"]
KIP_AT_S = 1.0
DURATION_S = 10.0
COMMAND_JITTER_S = 0.1


def kip() -> Scenario:
    return Scenario(
        name="kip",
        description="skeleton3d lying on its back kips up to standing and balances (paper 6.2.1, Fig. 9)",
        characters=[supine_config("skeleton3d")],
        duration_s=DURATION_S,
        pools={"c0": list(POOL)},
        script=[f"{KIP_AT_S:g} kip"],
        command_jitter_s=COMMAND_JITTER_S,
        expected_sequence={"c0": list(SEQUENCE)},
    )
