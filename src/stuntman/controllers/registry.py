"""The controller registry: names -> classes, with errors that list what exists.

Built-in controllers are found automatically: every concrete ``Controller`` subclass defined in a module
of ``stuntman.controllers`` (set ``builtin = False`` on a helper class to keep it out). Third-party packages register through the entry-point group
``stuntman.controllers`` (each entry point names a ``Controller`` subclass).
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from importlib import metadata

import stuntman.controllers as _pkg
from stuntman.control.controller import Controller

ENTRY_POINT_GROUP = "stuntman.controllers"


def _discover() -> dict[str, type[Controller]]:
    """Every concrete Controller subclass defined in a module of this package (one file per controller
    family), keyed by its ``name``."""
    found: dict[str, type[Controller]] = {}
    for mod in sorted(pkgutil.iter_modules(_pkg.__path__), key=lambda m: m.name):
        if mod.name in ("registry",) or mod.name.startswith("_"):
            continue
        module = importlib.import_module(f"{_pkg.__name__}.{mod.name}")
        for _, obj in inspect.getmembers(module, inspect.isclass):
            if (issubclass(obj, Controller) and obj.__module__ == module.__name__
                    and not inspect.isabstract(obj) and getattr(obj, "builtin", True)):
                if obj.name in found and found[obj.name] is not obj:
                    raise RuntimeError(f"two controllers are named {obj.name!r}: {found[obj.name]} and {obj}")
                found[obj.name] = obj
    return found


_BUILTIN: dict[str, type[Controller]] = _discover()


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
