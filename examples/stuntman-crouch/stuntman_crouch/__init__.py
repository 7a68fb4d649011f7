"""An example stuntman plugin: ``crouch`` (``crouch.py``), a squat held by the ankle strategy, and the
scenario ``crouch-demo`` that uses it. Both are registered through entry points (pyproject.toml)."""

from __future__ import annotations

from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig
from stuntman_crouch.crouch import Crouch, CrouchParams

__all__ = ["Crouch", "CrouchParams", "crouch_demo"]


def crouch_demo() -> Scenario:
    return Scenario(
        name="crouch-demo",
        description="The plugin's crouch: on command the standing character lowers into a squat and holds it.",
        characters=[CharacterConfig("skeleton3d", "c0")],
        duration_s=6.0,
        pools={"c0": ["balance", "crouch", "default"]},
        script=["1.0 crouch"],
        expected_sequence={"c0": ["balance", "crouch"]},
    )
