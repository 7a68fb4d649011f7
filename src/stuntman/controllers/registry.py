"""The controller registry: names -> classes, with errors that list what exists.

Built-in controllers are found automatically: every concrete ``Controller`` subclass defined in a module
of ``stuntman.controllers`` (private classes, ``_Name``, and those with ``builtin = False`` are left out). Third-party packages register through the entry-point group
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


Entry = tuple[type[Controller], str]  # (class, providing distribution)


def _discover() -> dict[str, list[type[Controller]]]:
    """Every concrete Controller subclass defined in a module of this package (one file per controller
    family), keyed by its ``name``. One name may have one implementation per character kind (``fall``
    for the terminator and for the skeleton), never two for the same kind."""
    found: dict[str, list[type[Controller]]] = {}
    for mod in sorted(pkgutil.iter_modules(_pkg.__path__), key=lambda m: m.name):
        if mod.name in ("registry",) or mod.name.startswith("_"):
            continue
        module = importlib.import_module(f"{_pkg.__name__}.{mod.name}")
        for _, obj in inspect.getmembers(module, inspect.isclass):
            if (issubclass(obj, Controller) and obj.__module__ == module.__name__
                    and not inspect.isabstract(obj) and not obj.__name__.startswith("_")
                    and getattr(obj, "builtin", True)):
                same = found.setdefault(obj.name, [])
                clash = [c for c in same if set(c.characters) & set(obj.characters)]
                if clash:
                    raise RuntimeError(f"two controllers named {obj.name!r} support the same character: "
                                       f"{clash[0].__qualname__} and {obj.__qualname__}")
                same.append(obj)
    return found


_BUILTIN: dict[str, list[type[Controller]]] = _discover()


def _plugins() -> dict[str, list[Entry]]:
    found: dict[str, list[Entry]] = {}
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        cls = ep.load()
        found.setdefault(cls.name, []).append((cls, ep.dist.name if ep.dist else ep.value))
    return found


def registry() -> dict[str, list[Entry]]:
    """name -> [(class, providing package), ...] (one entry per supported character set)."""
    out = {n: [(c, "stuntman") for c in (cs if isinstance(cs, list) else [cs])] for n, cs in _BUILTIN.items()}
    for n, entries in _plugins().items():
        have = out.setdefault(n, [])
        for cls, pkg in entries:
            if not any(set(c.characters) & set(cls.characters) for c, _ in have):
                have.append((cls, pkg))
    return out


def names(kind: str | None = None) -> list[str]:
    return sorted(n for n, entries in registry().items()
                  if kind is None or any(kind in c.characters for c, _ in entries))


def lookup(name: str, kind: str | None = None) -> Entry:
    """The implementation of ``name`` for character ``kind`` (or the only/first one if kind is None)."""
    reg = registry()
    if name not in reg:
        raise KeyError(f"unknown controller {name!r}; valid: {', '.join(sorted(reg))}")
    entries = reg[name]
    if kind is None:
        return entries[0]
    for cls, pkg in entries:
        if kind in cls.characters:
            return cls, pkg
    kinds = sorted({k for c, _ in entries for k in c.characters})
    raise KeyError(f"controller {name!r} does not support {kind!r}; it supports: {', '.join(kinds)}")


def get_class(name: str, kind: str | None = None) -> type[Controller]:
    return lookup(name, kind)[0]


def make(name: str, info, params=None) -> Controller:
    """An instance of ``name`` for ``info``'s character; ``params`` (a params dataclass or a {field: value}
    mapping) only for controllers that declare ``params_cls`` (``stuntman.control.params``)."""
    cls = get_class(name, info.kind)
    if params is None:
        return cls(info)
    if getattr(cls, "params_cls", None) is None:
        raise ValueError(f"controller {name!r} declares no params dataclass; it cannot take params")
    return cls(info, params=params)
