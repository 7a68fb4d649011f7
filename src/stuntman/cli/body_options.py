"""The body and floor options every simulating command shares: ``--height``, ``--mass``, ``--sex`` (and
``--friction`` where a floor is simulated).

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
from stuntman.sim.world import FRICTION_RANGE, check_friction

_H = body_mod.HEIGHT_RANGE_M
_B = body_mod.BMI_RANGE

HEIGHT = typer.Option(None, "--height", help=f"Body height (m), {_H[0]:.2f}-{_H[1]:.2f}; default "
                      f"{anth.REFERENCE_HEIGHT_M:g}.")
MASS = typer.Option(None, "--mass", help=f"Body mass (kg), BMI {_B[0]:g}-{_B[1]:g} at the height; default "
                    f"{anth.REFERENCE_MASS_KG:g}.")
SEX = typer.Option(None, "--sex", help=f"Segment table and strength: {', '.join(anth.SEXES)} (default male).")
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


def character_kwargs(height: Optional[float] = None, mass: Optional[float] = None,
                     sex: Optional[str] = None) -> dict:
    """The validated body as ``CharacterConfig`` keywords (only the given ones)."""
    o = overrides(height, mass, sex)
    keys = {"height": "height_m", "mass": "mass_kg", "sex": "sex"}
    return {keys[k]: v for k, v in o.items()}
