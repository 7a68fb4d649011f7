"""Body and floor overrides that every scenario takes: ``height``, ``mass``, ``sex``, ``friction``, and the
``torque_velocity`` (1/0; characters.torque_velocity: default on for the terminator, off for the skeleton) and
``floor_contact`` (sim.world.FLOOR_CONTACTS; default damped for the terminator's worlds, stiff otherwise).

They are scenario parameters like any other (``stuntman run fig1 --param friction=0.8`` is the same as
``--friction 0.8``), but they are not the scenario factory's own: ``split`` takes them out of a parameter
dict, ``apply`` sets them on a built ``Scenario``. The body values go to every character of the scenario
(``CharacterConfig.height_m``, ``mass_kg``, ``sex``); ``friction`` becomes ``Scenario.floor_friction``.
Values are validated before anything is simulated (``ValueError`` with a one-line message naming the
valid range).
"""

from __future__ import annotations

from stuntman.characters import body as body_mod
from stuntman.scenarios.base import Scenario
from stuntman.sim.world import check_floor_contact, check_friction

NAMES = ("height", "mass", "sex", "friction", "torque_velocity", "floor_contact")
_TRUE, _FALSE = ("1", "true", "yes", "on"), ("0", "false", "no", "off")


def split(params: dict | None) -> tuple[dict, dict]:
    """(overrides, the scenario factory's own parameters); ``None`` values are dropped."""
    params = {k: v for k, v in (params or {}).items() if v is not None}
    over = {k: params.pop(k) for k in NAMES if k in params}
    return over, params


def apply(sc: Scenario, over: dict) -> Scenario:
    """Set the overrides on ``sc`` (in place; returned for convenience) after validating them."""
    if not over:
        return sc
    if "friction" in over:
        try:
            mu = float(over["friction"])
        except (TypeError, ValueError):
            raise ValueError(f"friction {over['friction']!r} is not a number") from None
        sc.floor_friction = check_friction(mu)
    if "floor_contact" in over:
        sc.floor_contact = check_floor_contact(str(over["floor_contact"]))
    if "torque_velocity" in over:
        v = str(over["torque_velocity"]).lower()
        if v not in _TRUE + _FALSE:
            raise ValueError(f"torque_velocity {over['torque_velocity']!r}: valid: {', '.join(_TRUE + _FALSE)}")
        for cfg in sc.characters:
            cfg.torque_velocity = v in _TRUE
    for cfg in sc.characters:
        h = float(over["height"]) if "height" in over else cfg.height_m
        m = float(over["mass"]) if "mass" in over else cfg.mass_kg
        sex = str(over["sex"]) if "sex" in over else cfg.sex
        body_mod.check_body(h, m, sex)
        cfg.height_m, cfg.mass_kg, cfg.sex = h, m, sex
    return sc
