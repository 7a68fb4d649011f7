"""What a scenario is: characters, props, controller pools, a command script and a duration."""

from __future__ import annotations

import dataclasses

from stuntman.sim.world import CharacterConfig, PropConfig


@dataclasses.dataclass
class Scenario:
    """A named, reproducible set-up.

    ``pools`` maps a character name to its controller names (pool order breaks score ties); characters
    without an entry get every registered controller that supports their kind. ``script`` holds timed
    command lines (see ``stuntman.control.commands``). The seed perturbs the initial joint angles by up
    to ``joint_noise_rad`` and shifts every scripted command later by up to ``command_jitter_s``.
    """

    name: str
    description: str
    characters: list[CharacterConfig]
    duration_s: float
    props: list[PropConfig] = dataclasses.field(default_factory=list)
    pools: dict[str, list[str]] = dataclasses.field(default_factory=dict)
    script: list[str] = dataclasses.field(default_factory=list)
    joint_noise_rad: float = 0.01
    command_jitter_s: float = 0.1
    fallback: str = "default"
    expected_sequence: dict[str, list[str]] = dataclasses.field(default_factory=dict)  # documentation/tests
    floor_friction: float = 1.0  # sliding friction of every floor (and stairs) contact; see sim.world
    floor_contact: str | None = None  # floor (and stairs) contact, sim.world.FLOOR_CONTACTS; None: sim.world.default_floor_contact
