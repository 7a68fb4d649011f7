"""``tackle``: two 3D characters, each with its own supervisor; one walks at the other and tackles it (paper
Fig. 11).

The tackler starts standing ``DISTANCE_M`` behind the target (pelvis to pelvis, placed on the walk's measured
path: the 3D ``walk`` drifts ``TARGET_Y_M`` to the right over its first 2 m), who faces across the tackler's
path. At ``WALK_AT_S`` the tackler walks (``walk``, ~1.05 m/s) and at ``TACKLE_AT_S`` (scripted, as in the
paper: "the timing of the tackle is scripted"; the seed delays each command by up to 0.1 s) it tackles from the
walk (``tackle``'s moving takeoff: one long lunge step with the trunk pitched forward and the arms reaching,
then a drive off the lead foot; the arms close around what they strike). Nothing passes between the characters
but the simulation's contact forces. The target's ``balance`` fails on the impact; it falls (``fall`` or
``default``), comes to rest, and gets up (``rollover`` if supine, ``prone-to-standing``) back to ``balance``.
The tackler stays down (``default``): its own get-up would collide with the target lying beside it.
Each character's events are logged apart (``character`` field; ``summary.json`` per character).

Measured (seeds 0-9): the tackle strikes (tackle's success: struck, down, at rest) 10/10; the target is back in
``balance`` 10/10, 25.7-42.4 s into the run (hence ``DURATION_S``; at 40 s only 7/10 had finished). The strike
comes 0.15-0.3 s after the tackle began, at the end of the lunge step in 8 seeds and early in the drive in 2;
the target's balance fails 0.1-0.3 s after the command. Placing the target further (2.45 m / 2.6 m) gives
10/10 / 9/10 strikes but only 7/10 get-ups each; commanding earlier (3.3 s / 3.2 s at 2.3 m) 9/10 / 8/10 strikes.

Since the supervisor's space rule (issue 14; ``control.supervisor`` rules 6-8) the target's get-ups wait while
the tackler lies against it (touching it), are tried anyway once neither body has moved for 3 s, and no
controller is activated more than 3 times in the fall. Seeds 0-4: back in balance 3/5 (38.8-46.3 s), seeds 0
and 4 end in a logged ``gave-up``; before the rule 5/5 (28.2-42.0 s), ``prone-to-standing`` up to 3 times.
"""

from __future__ import annotations

from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig

DISTANCE_M = 2.3  # pelvis to pelvis along x at the start
TARGET_Y_M = -0.07  # the target stands on the walk's path (its mean lateral drift at ~2 m)
TARGET_YAW_DEG = 90.0  # the target faces across the tackler's path
WALK_AT_S = 1.0
TACKLE_AT_S = 3.5  # the tackler's COM is then ~0.65 m short of the target's pelvis, at ~1.0 m/s
TAKEOFF_DEG = 12.0
DURATION_S = 50.0
TACKLER_POOL = ["balance", "walk", "tackle", "fall", "default"]
TARGET_POOL = ["balance", "protective-step", "fall", "rollover", "prone-to-standing", "default"]
TACKLER_SEQUENCE = ["balance", "walk", "tackle", "default"]
# the target: balance, default (while the tackler is on it), [fall, default], get-ups, balance
TARGET_ENDS_WITH = ["rollover", "prone-to-standing", "balance"]


def tackle() -> Scenario:
    return Scenario(
        name="tackle",
        description="two skeletons with their own supervisors: a walk, a tackle from the walk, a fall, a get-up",
        characters=[CharacterConfig("skeleton3d", "tackler"),
                    CharacterConfig("skeleton3d", "target", x=DISTANCE_M, y=TARGET_Y_M, yaw_deg=TARGET_YAW_DEG)],
        duration_s=DURATION_S,
        pools={"tackler": list(TACKLER_POOL), "target": list(TARGET_POOL)},
        script=[f"{WALK_AT_S:g} tackler: walk", f"{TACKLE_AT_S:g} tackler: tackle {TAKEOFF_DEG:g}"],
        expected_sequence={"tackler": list(TACKLER_SEQUENCE),
                           "target": ["balance", "default"] + TARGET_ENDS_WITH},
    )
