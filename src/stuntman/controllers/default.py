"""``default``: relax into a protective, low-gain posture; the supervisor's fallback.

Description
    Drives every joint softly toward the ``relaxed`` pose: knees and hips flexed, arms forward, chin
    tucked. The low gains let the body give way to impacts instead of resisting them rigidly.

Pre-conditions
    Always holds, with the lowest weight (1): it can always do something sensible and guarantees nothing.

Post-conditions
    The character is at rest: |COM velocity| < 0.05 m/s and mean joint speed < 0.3 rad/s. It then holds
    that state while the supervisor polls for a controller that can do better (e.g. a get-up).

Expected performance (failure test)
    Never fails: it is the fallback.

Parameters
    ``GAINS`` (kp, kv per N m of strength).

Source
    Paper Figs. 3-4 ("default").
"""

from __future__ import annotations

from stuntman.control import conditions as C
from stuntman.control.controller import Command, Controller, GainRow, gain_vectors

GAINS = (GainRow("*", 0.6, 0.06),)


class Default(Controller):
    __doc__ = __doc__
    name = "default"
    weight = 1
    pre = C.Always("always (fallback)")
    post = C.at_rest()
    perf = C.Always("never fails")

    def __init__(self, info):
        super().__init__(info)
        kp, kv = gain_vectors(info, GAINS)
        self._cmd = Command("pd", info.pose_vector("relaxed"), kp, kv)

    def step(self, s) -> Command:
        return self._cmd
