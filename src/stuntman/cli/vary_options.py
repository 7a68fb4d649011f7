"""The body-and-floor variation options of ``evaluate`` and ``learn sample``: ``--vary`` with
``--height-range``, ``--bmi-range``, ``--friction-range``, ``--sexes`` or one ``--vary-spec`` file.

``distribution(...)`` turns them into a validated ``learn.variation.BodyFloorDistribution`` (``None``
without ``--vary``) or raises ``ValueError`` with a one-line message (report it with ``cli.common.fail``:
exit 2). A range option without ``--vary``, or a range option together with ``--vary-spec``, is an error.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Optional

import typer

from stuntman.learn import variation as var

VARY = typer.Option(False, "--vary", help="Draw each trial's body and floor from a distribution (defaults: "
                    "height 1.55-1.95 m, BMI 18.5-30, both sexes, friction 0.6-1.2).")
HEIGHT_RANGE = typer.Option(None, "--height-range", help="With --vary: height range LO-HI (m).")
BMI_RANGE = typer.Option(None, "--bmi-range", help="With --vary: BMI range LO-HI (kg/m^2).")
FRICTION_RANGE = typer.Option(None, "--friction-range", help="With --vary: floor friction range LO-HI.")
SEXES = typer.Option(None, "--sexes", help="With --vary: comma-separated sexes (male,female).")
VARY_SPEC = typer.Option(None, "--vary-spec", help="With --vary: JSON file with height_range_m, bmi_range, "
                         "sexes, friction_range.")


def distribution(vary: bool, height_range: Optional[str] = None, bmi_range: Optional[str] = None,
                 friction_range: Optional[str] = None, sexes: Optional[str] = None,
                 vary_spec: Optional[Path] = None,
                 base: Optional[var.BodyFloorDistribution] = None) -> Optional[var.BodyFloorDistribution]:
    """The distribution of the options; the range options replace those parts of ``base`` (default: the
    default ranges)."""
    given = {k: v for k, v in (("--height-range", height_range), ("--bmi-range", bmi_range),
                               ("--friction-range", friction_range), ("--sexes", sexes)) if v is not None}
    if not vary:
        if given or vary_spec is not None:
            raise ValueError(f"{next(iter(given), '--vary-spec')} needs --vary")
        return None
    if vary_spec is not None:
        if given:
            raise ValueError(f"give the ranges either in --vary-spec or as options, not both ({', '.join(given)})")
        return var.BodyFloorDistribution.from_file(vary_spec)
    kw = {}
    if height_range is not None:
        kw["height_range_m"] = var.parse_range(height_range, "--height-range")
    if bmi_range is not None:
        kw["bmi_range"] = var.parse_range(bmi_range, "--bmi-range")
    if friction_range is not None:
        kw["friction_range"] = var.parse_range(friction_range, "--friction-range")
    if sexes is not None:
        kw["sexes"] = var.parse_sexes(sexes)
    return dataclasses.replace(base or var.BodyFloorDistribution(), **kw).validate()
