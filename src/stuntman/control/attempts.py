"""The supervisor's memory of activations: what each one started from and how it ended (issue 14, item 4).

A get-up that fails is usually retried from the state its failure left (a failed ``prone-to-standing``
lowers the body back to prone lying, where its pre-conditions hold again), so without a memory a route
that cannot work from that state loops. The supervisor keeps one ``AttemptMemory`` per character:

* every activation is recorded with its *state signature* (``state_signature``): a small, coarse
  description of where the body was when the controller took over: its orientation (``Sensors.orientation``:
  upright, supine, prone, side, inverted), the pelvis height band (``low``: below the lying fraction of the
  standing pelvis height, ``high``: above the standing fraction, else ``mid``), whether the centre of
  mass is over the foot support, and whether another character is in the way (``Sensors.others_in_the_way``
  within ``CROWDED_CLEARANCE_M``: a route that failed against another body may still work once it has
  room). Two states with the same signature are "similar";
* its outcome (``success``, ``failure``, or ``ended`` when it was preempted or handed over before either)
  is added when it ends;
* ``blocked(name, signature)`` says why a controller is not to be chosen now: it failed
  ``FAILS_PER_STATE`` times from states with this signature, or it was activated ``ACTIVATIONS_PER_EPISODE``
  times (whatever their outcomes: a rollover that succeeds into a prone-to-standing that fails is no
  progress either), since the last ``reset``;
* ``reset`` starts a new episode (the supervisor calls it when a sustaining controller other than the
  fallback reaches its post-condition: the character is back in a held state such as balance, so the
  next fall starts with a clean memory). The attempt list itself is kept for the record.

The signature is deliberately coarse: a finer one (joint angles, exact positions) would rarely repeat, and
a route that failed twice from prone lying would be retried from "another" prone lying forever.
``ACTIVATIONS_PER_EPISODE`` bounds that case too: no controller is activated more than that often in one
episode (the supervisor never applies it to its fallback).
"""

from __future__ import annotations

import dataclasses
from collections import Counter

from stuntman.sim.sensors import LYING_PELVIS_FRAC, STANDING_PELVIS_FRAC

FAILS_PER_STATE = 2  # failures from similar states after which a controller is not chosen from such a state
ACTIVATIONS_PER_EPISODE = 3  # activations after which it is not chosen again in this episode (issue 14's check)

CROWDED_CLEARANCE_M = 0.3  # another character this close (or touching) makes the state "crowded"

Signature = tuple[str, str, bool, bool]


def state_signature(s) -> Signature:
    """(orientation, pelvis height band, COM over the foot support, another character in the way) of the
    sensed state ``s``."""
    frac = s.pelvis_height / s.info.standing_pelvis_height_m
    band = "low" if frac < LYING_PELVIS_FRAC else "high" if frac > STANDING_PELVIS_FRAC else "mid"
    crowded = bool(s.others) and bool(s.others_in_the_way(CROWDED_CLEARANCE_M))
    return (s.orientation, band, bool(s.com_in_support), crowded)


def signature_dict(sig: Signature) -> dict:
    """The signature as the decision log writes it."""
    return {"orientation": sig[0], "height": sig[1], "com_over_feet": sig[2], "crowded": sig[3]}


@dataclasses.dataclass
class Attempt:
    """One activation: which controller, when (s), from which state, and how it ended (None: still active)."""

    controller: str
    t: float
    state: Signature
    outcome: str | None = None
    t_end: float | None = None

    def as_dict(self) -> dict:
        return {"controller": self.controller, "t": round(self.t, 4), "state": signature_dict(self.state),
                "outcome": self.outcome, "t_end": None if self.t_end is None else round(self.t_end, 4)}


class AttemptMemory:
    """Activations, outcomes and the failure counts of the current episode (see the module docstring)."""

    def __init__(self, fails_per_state: int = FAILS_PER_STATE,
                 activations_per_episode: int = ACTIVATIONS_PER_EPISODE):
        self.fails_per_state = fails_per_state
        self.activations_per_episode = activations_per_episode
        self.attempts: list[Attempt] = []
        self._by_state: Counter = Counter()  # (controller, signature) -> failures this episode
        self._by_controller: Counter = Counter()  # controller -> failures this episode
        self._starts: Counter = Counter()  # controller -> activations this episode
        self._capped = False  # some controller reached activations_per_episode this episode

    @property
    def empty(self) -> bool:
        """Nothing can be blocked this episode (the supervisor's fast path): no failure, and no controller
        activated up to the limit."""
        return not self._by_controller and not self._capped

    def start(self, controller: str, t: float, sig: Signature, counted: bool = True) -> Attempt:
        """Record an activation (``counted=False``: the fallback's, which no limit applies to)."""
        a = Attempt(controller, t, sig)
        self.attempts.append(a)
        if counted:
            self._starts[controller] += 1
            if self._starts[controller] >= self.activations_per_episode:
                self._capped = True
        return a

    def end(self, attempt: Attempt | None, outcome: str, t: float) -> None:
        """Close ``attempt`` with ``outcome``; a failure counts toward blocking its controller."""
        if attempt is None or attempt.outcome is not None:
            return
        attempt.outcome, attempt.t_end = outcome, t
        if outcome == "failure":
            self._by_state[(attempt.controller, attempt.state)] += 1
            self._by_controller[attempt.controller] += 1

    def failures(self, controller: str, sig: Signature | None = None) -> int:
        """Failures of ``controller`` this episode (from states with signature ``sig``, if given)."""
        return self._by_controller[controller] if sig is None else self._by_state[(controller, sig)]

    def blocked(self, controller: str, sig: Signature) -> str | None:
        """Why ``controller`` is not to be chosen from a state with signature ``sig`` (None: it may be)."""
        n = self._starts[controller]
        if n >= self.activations_per_episode:
            return f"activated {n} times since the last held state (limit {self.activations_per_episode})"
        if self._by_controller[controller] == 0:
            return None
        k = self._by_state[(controller, sig)]
        if k >= self.fails_per_state:
            return (f"failed {k} times from similar states "
                    f"({', '.join(f'{key}={v}' for key, v in signature_dict(sig).items())})")
        return None

    def reset(self) -> None:
        """A new episode: forget the failure counts (the attempt list stays)."""
        self._by_state.clear()
        self._by_controller.clear()
        self._starts.clear()
        self._capped = False
