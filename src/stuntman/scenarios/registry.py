"""Scenario registry (built-ins plus the ``stuntman.scenarios`` entry-point group)."""

from __future__ import annotations

from importlib import metadata
from typing import Callable

import inspect

from stuntman.scenarios.base import Scenario
from stuntman.scenarios.chair3d import chair
from stuntman.scenarios.crowd import crowd
from stuntman.scenarios.falls import falls
from stuntman.scenarios.fig1 import fig1, fig1_repush
from stuntman.scenarios.getup import supine_rise
from stuntman.scenarios.kip import kip
from stuntman.scenarios.stand import stand_2d, stand_3d
from stuntman.scenarios.stunts import stairs_dive
from stuntman.scenarios.tackle import tackle
from stuntman.scenarios.walk3d import walk_3d
from stuntman.scenarios.terminator import terminator, terminator_ball

ENTRY_POINT_GROUP = "stuntman.scenarios"

_BUILTIN: dict[str, Callable[..., Scenario]] = {
    "stand-2d": stand_2d, "stand-3d": stand_3d, "crowd": crowd,
    "terminator": terminator, "terminator-ball": terminator_ball, "falls": falls,
    "fig1": fig1, "fig1-repush": fig1_repush, "chair": chair, "stairs-dive": stairs_dive,
    "walk-3d": walk_3d, "supine-rise": supine_rise,
    "tackle": tackle, "kip": kip,
}


def registry() -> dict[str, tuple[Callable[[], Scenario], str]]:
    out = {n: (f, "stuntman") for n, f in _BUILTIN.items()}
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        out.setdefault(ep.name, (ep.load(), ep.dist.name if ep.dist else ep.value))
    return out


def names() -> list[str]:
    return sorted(registry())


def parameters(name: str) -> list[str]:
    """Keyword parameters a scenario factory takes (e.g. crowd's ``n``)."""
    f = registry()[name][0]
    return [p for p in inspect.signature(f).parameters]


def get(name: str, **params) -> Scenario:
    reg = registry()
    if name not in reg:
        raise KeyError(f"unknown scenario {name!r}; valid: {', '.join(sorted(reg))}")
    params = {k: v for k, v in params.items() if v is not None}
    allowed = parameters(name)
    bad = [k for k in params if k not in allowed]
    if bad:
        raise KeyError(f"scenario {name!r} takes no parameter {', '.join(bad)}; it takes: {', '.join(allowed) or 'none'}")
    return reg[name][0](**params)
