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
    ``DefaultParams``: ``gains`` (kp, kv per N m of strength).

Source
    Paper Figs. 3-4 ("default").
"""

from __future__ import annotations

import dataclasses

from stuntman.control import conditions as C
from stuntman.control.controller import Command, Controller, GainRow, gain_vectors
from stuntman.control.params import Params


@dataclasses.dataclass(frozen=True)
class DefaultParams(Params):
    """Tunables of ``default``. Defaults: the values it was written and tested with."""

    gains: tuple[GainRow, ...] = (GainRow("*", 0.6, 0.06),)  # kp, kv per N m of strength: soft, gives way


class Default(Controller):
    __doc__ = __doc__
    name = "default"
    weight = 1
    pre = C.Always("always (fallback)")
    post = C.at_rest()
    perf = C.Always("never fails")
    params_cls = DefaultParams

    def __init__(self, info, params=None):
        super().__init__(info, params)
        kp, kv = gain_vectors(info, self.params.gains)
        self._cmd = Command("pd", info.pose_vector("relaxed"), kp, kv)

    def step(self, s) -> Command:
        return self._cmd
