"""The 2D terminator scenarios: the paper's long animation sequence (6.3) and its Fig. 12.

``terminator``: balance -> sit -> lean-forward -> rise -> balance -> walk -> step-to-stand -> balance ->
dive -> default -> kneel -> kneel-to-stand -> balance -> step-forward -> step-to-stand -> balance ->
step-back -> step-to-stand -> balance -> fall -> default, from the timed script ``scripts/terminator.txt``
with one push that causes the final fall. The seed varies the initial posture and shifts the command
times by up to 0.2 s.

``terminator-ball``: a thrown ball (a logged perturbation) strikes the head of the balancing terminator,
which takes a protective step and returns to balance: balance -> stand-to-step -> step-to-stand -> balance.
"""

from __future__ import annotations

from importlib import resources

from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig, PropConfig

TERMINATOR_POOL = ["balance", "sit", "lean-forward", "rise", "walk", "step-to-stand", "stand-to-step",
                   "step-forward", "step-back", "dive", "fall", "kneel", "kneel-to-stand", "default"]
TERMINATOR_SEQUENCE = ["balance", "sit", "lean-forward", "rise", "balance", "walk", "step-to-stand", "balance",
                       "dive", "default", "kneel", "kneel-to-stand", "balance", "step-forward", "step-to-stand",
                       "balance", "step-back", "step-to-stand", "balance", "fall", "default"]
CHAIR_X_M = -0.35  # the chair stands behind the terminator, its seat's front edge just behind the heels
COMMAND_JITTER_S = 0.2
TERMINATOR_DURATION_S = 63.0
BALL_SPEED_MPS = 5.0


def script_lines(name: str) -> list[str]:
    text = resources.files("stuntman.scenarios").joinpath("scripts", f"{name}.txt").read_text()
    return [ln for ln in text.splitlines() if ln.split("#", 1)[0].strip()]


def terminator() -> Scenario:
    return Scenario(
        name="terminator",
        description="the paper's 2D sequence: sit, rise, walk, dive, get up, step, step back, pushed over",
        characters=[CharacterConfig("terminator2d", "c0")],
        props=[PropConfig("chair", x=CHAIR_X_M)],
        duration_s=TERMINATOR_DURATION_S,
        pools={"c0": list(TERMINATOR_POOL)},
        script=script_lines("terminator"),
        command_jitter_s=COMMAND_JITTER_S,
        expected_sequence={"c0": list(TERMINATOR_SEQUENCE)},
    )


def terminator_ball() -> Scenario:
    return Scenario(
        name="terminator-ball",
        description="paper Fig. 12: a ball hits the head of the balancing terminator, which steps and recovers",
        characters=[CharacterConfig("terminator2d", "c0")],
        props=[PropConfig("ball", x=4.0, y=1.0)],
        duration_s=8.0,
        pools={"c0": ["balance", "stand-to-step", "step-to-stand", "fall", "default"]},
        script=[f"2.0 throw {BALL_SPEED_MPS:g}"],
        expected_sequence={"c0": ["balance", "stand-to-step", "step-to-stand", "balance"]},
    )
