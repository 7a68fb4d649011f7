"""The body and floor options every simulating command shares: ``--height``, ``--mass``, ``--sex`` (and
``--friction`` where a floor is simulated), and the human limits ``--torque-velocity/--no-torque-velocity``
and ``--floor-contact`` where episodes are run (``limits``; scenarios take them as ``--param``).

Use in a typer command::

    height: Optional[float] = body_options.HEIGHT, mass: Optional[float] = body_options.MASS,
    sex: Optional[str] = body_options.SEX, friction: Optional[float] = body_options.FRICTION

then ``body_options.overrides(height, mass, sex, friction)`` gives the validated overrides dict (the
scenario parameters of ``scenarios.overrides``: pass it in ``params=`` to ``stuntman.run``/``Session``),
or raises ``ValueError`` with a one-line message naming the valid range (report it with
``cli.common.fail``: exit 2). ``body_options.character_kwargs(...)`` gives the same as ``CharacterConfig``
keywords (``height_m``, ``mass_kg``, ``sex``) for code that builds characters itself.
"""

from __future__ import annotations

from typing import Optional

import typer

from stuntman.characters import anthropometry as anth
from stuntman.characters import body as body_mod
from stuntman.sim.world import FLOOR_CONTACTS, FRICTION_RANGE, check_floor_contact, check_friction

_H = body_mod.HEIGHT_RANGE_M
_B = body_mod.BMI_RANGE

HEIGHT = typer.Option(None, "--height", help=f"Body height (m), {_H[0]:.2f}-{_H[1]:.2f}; default "
                      f"{anth.REFERENCE_HEIGHT_M:g}.")
MASS = typer.Option(None, "--mass", help=f"Body mass (kg), BMI {_B[0]:g}-{_B[1]:g} at the height; default "
                    f"{anth.REFERENCE_MASS_KG:g}.")
SEX = typer.Option(None, "--sex", help=f"Segment table and strength: {', '.join(anth.SEXES)} (default male).")
TORQUE_VELOCITY = typer.Option(None, "--torque-velocity/--no-torque-velocity",
                               help="Human torque-velocity limits on every character (default: each kind's: on "
                                    "for the terminator, off for the skeleton).")
FLOOR_CONTACT = typer.Option(None, "--floor-contact", help=f"Floor contact: {', '.join(FLOOR_CONTACTS)} (default: "
                             "damped for the terminator's worlds, stiff otherwise).")
FRICTION = typer.Option(None, "--friction", help=f"Floor friction coefficient, {FRICTION_RANGE[0]:g}-"
                        f"{FRICTION_RANGE[1]:g} (default 1.0).")


def overrides(height: Optional[float] = None, mass: Optional[float] = None, sex: Optional[str] = None,
              friction: Optional[float] = None) -> dict:
    """Validated scenario overrides (only the given ones); ``ValueError`` on a value out of range."""
    h = anth.REFERENCE_HEIGHT_M if height is None else float(height)
    m = anth.REFERENCE_MASS_KG if mass is None else float(mass)
    body_mod.check_body(h, m, "male" if sex is None else sex)
    out: dict = {}
    if height is not None:
        out["height"] = h
    if mass is not None:
        out["mass"] = m
    if sex is not None:
        out["sex"] = sex
    if friction is not None:
        out["friction"] = check_friction(friction)
    return out


def limits(torque_velocity: Optional[bool] = None, floor_contact: Optional[str] = None) -> dict:
    """The human limits as ``learn.episode`` keywords (only the given ones); ``ValueError`` (naming the valid
    floor contacts) for an unknown floor contact."""
    out: dict = {}
    if torque_velocity is not None:
        out["torque_velocity"] = bool(torque_velocity)
    if floor_contact is not None:
        out["floor_contact"] = check_floor_contact(floor_contact)
    return out


def character_kwargs(height: Optional[float] = None, mass: Optional[float] = None,
                     sex: Optional[str] = None) -> dict:
    """The validated body as ``CharacterConfig`` keywords (only the given ones)."""
    o = overrides(height, mass, sex)
    keys = {"height": "height_m", "mass": "mass_kg", "sex": "sex"}
    return {keys[k]: v for k, v in o.items()}
