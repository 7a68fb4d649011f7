"""The controller registry: names -> classes, with errors that list what exists.

Built-in controllers register here; third-party packages register through the entry-point group
``stuntman.controllers`` (each entry point names a ``Controller`` subclass).
"""

from __future__ import annotations

from importlib import metadata

from stuntman.control.controller import Controller
from stuntman.controllers.balance import Balance
from stuntman.controllers.default import Default

ENTRY_POINT_GROUP = "stuntman.controllers"

_BUILTIN: dict[str, type[Controller]] = {c.name: c for c in (Balance, Default)}


def _plugins() -> dict[str, tuple[type[Controller], str]]:
    found = {}
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        cls = ep.load()
        found[cls.name] = (cls, ep.dist.name if ep.dist else ep.value)
    return found


def registry() -> dict[str, tuple[type[Controller], str]]:
    """name -> (class, providing package)."""
    out = {n: (c, "stuntman") for n, c in _BUILTIN.items()}
    for n, v in _plugins().items():
        out.setdefault(n, v)
    return out


def names(kind: str | None = None) -> list[str]:
    reg = registry()
    return sorted(n for n, (c, _) in reg.items() if kind is None or kind in c.characters)


def make(name: str, info) -> Controller:
    reg = registry()
    if name not in reg:
        raise KeyError(f"unknown controller {name!r}; valid: {', '.join(sorted(reg))}")
    return reg[name][0](info)
