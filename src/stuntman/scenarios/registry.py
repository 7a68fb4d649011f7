"""Scenario registry (built-ins plus the ``stuntman.scenarios`` entry-point group)."""

from __future__ import annotations

from importlib import metadata
from typing import Callable

from stuntman.scenarios.base import Scenario
from stuntman.scenarios.stand import stand_2d, stand_3d

ENTRY_POINT_GROUP = "stuntman.scenarios"

_BUILTIN: dict[str, Callable[[], Scenario]] = {"stand-2d": stand_2d, "stand-3d": stand_3d}


def registry() -> dict[str, tuple[Callable[[], Scenario], str]]:
    out = {n: (f, "stuntman") for n, f in _BUILTIN.items()}
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        out.setdefault(ep.name, (ep.load(), ep.dist.name if ep.dist else ep.value))
    return out


def names() -> list[str]:
    return sorted(registry())


def get(name: str) -> Scenario:
    reg = registry()
    if name not in reg:
        raise KeyError(f"unknown scenario {name!r}; valid: {', '.join(sorted(reg))}")
    return reg[name][0]()
