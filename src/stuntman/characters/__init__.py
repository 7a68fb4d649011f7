"""Anthropometric characters built with MjSpec from data tables.

``build_character(kind, height_m, mass_kg)`` returns ``(spec, CharacterInfo)``; ``KINDS`` lists the kinds.
"""

from stuntman.characters.build import KINDS, CharacterInfo, build_character
from stuntman.characters.poses import POSES_DEG

__all__ = ["KINDS", "CharacterInfo", "build_character", "POSES_DEG"]
