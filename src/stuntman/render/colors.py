"""One colour per controller name and per character, the same in every plot, video and replay page.

Controller colours depend on the name alone (never on the order in which controllers appear in a run):
the built-in controllers have fixed pastel colours from ``CONTROLLER_COLOURS`` (light enough for dark
text on a timeline band, distinct from the saturated event-mark colours); any other name gets a colour
from a hash of the name (``hashlib.blake2b``, stable across processes, unlike Python's ``hash``) in
the same pastel range. A composite's child logged as ``"composite/child"`` takes its child's colour
when the child is a built-in controller.

Character colours depend on the character's index in the scene: character 0 keeps the skeleton's own
trunk blue, the next ones get clearly different hues (``CHARACTER_COLOURS``, then repeating). The
trunk (the geoms of the bodies ``<character>/<b>`` for ``b`` in ``CHARACTER_TINT_BODIES``) is drawn in
the character's colour in videos and on the replay page, and its name label uses the same colour.

The sky (``SKY_TOP`` to ``SKY_HORIZON``) is shared by videos and the replay page too.

Colours are ``'#rrggbb'`` strings (matplotlib, HTML and PIL all take them); :func:`rgb01` converts.
"""

from __future__ import annotations

import colorsys
import hashlib
from collections.abc import Iterable

# Built-in controller names -> colour. Controllers that often follow one another (balance/fall/default,
# rollover/prone-to-standing) are far apart in hue.
CONTROLLER_COLOURS: dict[str, str] = {
    "balance": "#8dd3c7",
    "default": "#bebada",
    "fall": "#fb8072",
    "rollover": "#80b1d3",
    "prone-to-standing": "#fdb462",
    "supine-to-standing": "#b3de69",
    "protective-step": "#fccde5",
    "walk": "#ffffb3",
    "sit": "#bc80bd",
    "rise": "#ccebc5",
    "stand": "#ffed6f",
    "dive": "#d9d9d9",
    "kip": "#e5c494",
    "kneel": "#b3e2cd",
    "kneel-from-back": "#cbd5e8",
    "kneel-to-stand": "#f4cae4",
    "kneel-to-stand-lunge": "#e6f5c9",
    "lean-forward": "#fff2ae",
    "plunge-and-roll": "#f1e2cc",
    "prone-to-all-fours": "#decbe4",
    "stand-to-step": "#fed9a6",
    "step-back": "#e5d8bd",
    "step-forward": "#fddaec",
    "step-to-stand": "#c7e9c0",
    "tackle": "#f2b8a2",
}
HASHED_LIGHTNESS = 0.76  # HLS lightness of hash-based colours (pastel, like the fixed palette)
HASHED_SATURATION = 0.62
NO_CONTROLLER_COLOUR = "#d0d0d0"  # for None / an empty name
CHILD_SEPARATOR = "/"

# Character index -> colour; index 0 is the skeleton's trunk colour (characters.build "trunk").
CHARACTER_COLOURS: tuple[str, ...] = (
    "#4066b3",  # blue
    "#e07b1f",  # orange
    "#2e9e55",  # green
    "#9b4fc4",  # purple
    "#c9a820",  # mustard
    "#1fa3b5",  # teal
    "#c23b6e",  # raspberry
    "#6b7a2a",  # olive
)
CHARACTER_TINT_BODIES = ("pelvis", "torso")  # the trunk: drawn in the character's colour

# The sky of videos and of the replay page: linear in the height of the view direction (its sine of
# elevation), SKY_TOP at the zenith, SKY_HORIZON at the horizon, and 2 * SKY_HORIZON - SKY_TOP at the nadir
# (MuJoCo's gradient skybox; the horizon is chosen so that the nadir needs no clipping).
SKY_TOP = "#9cb8d9"
SKY_HORIZON = "#cddbec"


def _hashed(name: str) -> str:
    digest = hashlib.blake2b(name.encode("utf-8"), digest_size=8).digest()
    hue = int.from_bytes(digest, "big") / 2.0 ** 64
    r, g, b = colorsys.hls_to_rgb(hue, HASHED_LIGHTNESS, HASHED_SATURATION)
    return "#{:02x}{:02x}{:02x}".format(*(round(255 * v) for v in (r, g, b)))


def controller_colour(name: str | None) -> str:
    """The colour of controller ``name``: fixed for built-in names, hash-based for any other."""
    if not name:
        return NO_CONTROLLER_COLOUR
    name = str(name)
    if name in CONTROLLER_COLOURS:
        return CONTROLLER_COLOURS[name]
    child = name.rsplit(CHILD_SEPARATOR, 1)[-1]
    if child in CONTROLLER_COLOURS:
        return CONTROLLER_COLOURS[child]
    return _hashed(name)


def controller_colours(names: Iterable[str]) -> dict[str, str]:
    """``{name: controller_colour(name)}`` for the distinct names, in order of first appearance."""
    return {str(n): controller_colour(n) for n in dict.fromkeys(str(n) for n in names)}


def character_colour(index: int) -> str:
    """The colour of the scene's ``index``-th character (0-based)."""
    return CHARACTER_COLOURS[int(index) % len(CHARACTER_COLOURS)]


def rgb01(colour: str) -> tuple[float, float, float]:
    """``'#rrggbb'`` as three floats in [0, 1]."""
    value = colour.lstrip("#")
    return tuple(int(value[i:i + 2], 16) / 255.0 for i in (0, 2, 4))


def rgb255(colour: str) -> tuple[int, int, int]:
    """``'#rrggbb'`` as three ints in [0, 255]."""
    value = colour.lstrip("#")
    return tuple(int(value[i:i + 2], 16) for i in (0, 2, 4))
