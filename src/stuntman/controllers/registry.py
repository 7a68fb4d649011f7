"""The controller registry: names -> classes, with errors that list what exists.

Built-in controllers are found automatically: every concrete ``Controller`` subclass defined in a module
of ``stuntman.controllers`` or of its skill-family subpackages (``standing/``, ``getup/``, ...), searched
recursively; private modules (``_name``), the families' ``common`` modules and this one are skipped, and so
are private classes, ``_Name``, and those with ``builtin = False``.
Those with ``default_pool = False`` (the learned policies) are registered but join a scenario's pool only
when it names them (``pool_names``).
Third-party packages register through the entry-point group ``stuntman.controllers`` (each entry point
names a ``Controller`` subclass).

Plugins are loaded guarded and scanned once per process (``plugin_problems()``, ``rescan_plugins()``): a
plugin that raises on import, names a missing attribute, or whose entry point is not a concrete
``Controller`` class is skipped and reported in one line; so is one that registers a name stuntman
already provides (a clash naming both packages: the built-in is kept). Each problem is logged once, as a
warning on the ``stuntman.plugins`` logger, when the plugins are first scanned.
"""

from __future__ import annotations

import difflib
import functools
import importlib
import inspect
import logging
import pkgutil
from importlib import metadata
from pathlib import Path

import stuntman.controllers as _pkg
from stuntman.control.controller import Controller
from stuntman.controllers._moved import current_class_path  # re-exported: bundles made before the layout

__all__ = ["current_class_path", "did_you_mean", "get_class", "lookup", "make", "names", "pool_names", "registry",
           "source_file", "unknown"]

ENTRY_POINT_GROUP = "stuntman.controllers"
BUILTIN_PACKAGE = "stuntman"
SUGGESTIONS = 3  # at most this many "did you mean" names
SUGGESTION_CUTOFF = 0.6  # difflib similarity a name needs to be suggested

LOG = logging.getLogger("stuntman.plugins")

Entry = tuple[type[Controller], str]  # (class, providing distribution)


def did_you_mean(name: str, valid) -> str:
    """``"did you mean 'balance'? "`` for the closest valid names (difflib), or ``""``."""
    close = difflib.get_close_matches(str(name), [str(v) for v in valid], n=SUGGESTIONS, cutoff=SUGGESTION_CUTOFF)
    if not close:
        return ""
    return "did you mean " + " or ".join(repr(c) for c in close) + "? "


def unknown(what: str, name: str, valid) -> str:
    """The one-line message for an unknown name: the closest names, then every valid one."""
    valid = sorted(valid)
    return f"unknown {what} {name!r}; {did_you_mean(name, valid)}valid: {', '.join(valid)}"


SKIPPED_MODULES = ("registry", "common")  # not controller modules (the registry; a family's shared helpers)


def controller_modules() -> list[str]:
    """The dotted names of the modules that may define built-in controllers, sorted: every module of this
    package and of its subpackages (recursively) but private ones (``_name``, at any level) and
    ``SKIPPED_MODULES``; a subpackage's ``__init__`` defines none (it documents its family)."""
    out = []
    for mod in pkgutil.walk_packages(_pkg.__path__, prefix=f"{_pkg.__name__}."):
        last = mod.name.rsplit(".", 1)[-1]
        parts = mod.name[len(_pkg.__name__) + 1:].split(".")
        if mod.ispkg or last in SKIPPED_MODULES or any(p.startswith("_") for p in parts):
            continue
        out.append(mod.name)
    return sorted(out)


def source_file(cls) -> str:
    """Where a controller class is defined: its file relative to the ``stuntman`` package for a built-in
    (``controllers/getup/rollover.py``), the file's full path for a plugin (its module's name where the
    file is unknown)."""
    try:
        path = Path(inspect.getsourcefile(cls) or "")
    except TypeError:  # a class without a file (built in a session, a C extension)
        return cls.__module__
    if not path.name:
        return cls.__module__
    root = Path(_pkg.__file__).resolve().parent.parent  # .../stuntman
    try:
        return path.resolve().relative_to(root).as_posix()
    except ValueError:
        return str(path)


def _discover() -> dict[str, list[type[Controller]]]:
    """Every concrete Controller subclass defined in a controller module (``controller_modules``: one file
    per controller or per small family), keyed by its ``name``. One name may have one implementation per character kind (``fall``
    for the terminator and for the skeleton), never two for the same kind."""
    found: dict[str, list[type[Controller]]] = {}
    for name in controller_modules():
        module = importlib.import_module(name)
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


def _one_line(e: BaseException) -> str:
    text = " ".join(str(e).split())
    return f"{type(e).__name__}: {text}" if text else type(e).__name__


def entry_point_package(ep: metadata.EntryPoint) -> str:
    """The distribution that declares ``ep`` (its name), or the entry point's value if unknown."""
    return ep.dist.name if ep.dist is not None else ep.value


def load_entry_point(ep: metadata.EntryPoint) -> tuple[object | None, str | None]:
    """``(object, None)``, or ``(None, problem)`` if importing it raised (anything, including a missing
    module or attribute). Never raises, except KeyboardInterrupt."""
    pkg = entry_point_package(ep)
    try:
        return ep.load(), None
    except (Exception, SystemExit) as e:  # a broken plugin must not take the CLI down with it
        return None, f"plugin {pkg}: entry point {ep.name} = {ep.value} failed to load ({_one_line(e)}); skipped"


def _check_class(obj, ep: metadata.EntryPoint) -> str | None:
    """Why ``obj`` cannot be a registered controller, or None."""
    from stuntman.characters import KINDS

    pkg = entry_point_package(ep)
    where = f"plugin {pkg}: entry point {ep.name} = {ep.value}"
    if not (inspect.isclass(obj) and issubclass(obj, Controller)):
        what = type(obj).__name__ if not inspect.isclass(obj) else f"class {obj.__qualname__}"
        return f"{where} is not a Controller class (it is a {what}); skipped"
    if inspect.isabstract(obj):
        missing = ", ".join(sorted(obj.__abstractmethods__))
        return f"{where} is an abstract Controller (it does not implement {missing}); skipped"
    if not isinstance(obj.name, str) or not obj.name or obj.name == Controller.name:
        return f"{where} does not set a controller name (class attribute 'name'); skipped"
    bad = [k for k in obj.characters if k not in KINDS]
    if bad or not obj.characters:
        return (f"{where} names unknown character kinds {bad or list(obj.characters)}; valid: "
                f"{', '.join(KINDS)}; skipped")
    return None


@functools.lru_cache(maxsize=1)
def _scan() -> tuple[dict[str, list[Entry]], tuple[str, ...]]:
    """The plugin controllers (name -> entries) and one line per plugin problem. Scanned once per process
    (see ``rescan_plugins``); each problem is logged once, here."""
    found: dict[str, list[Entry]] = {}
    problems: list[str] = []
    eps = sorted(metadata.entry_points(group=ENTRY_POINT_GROUP), key=lambda e: (entry_point_package(e), e.name))
    for ep in eps:
        obj, problem = load_entry_point(ep)
        problem = problem or _check_class(obj, ep)
        if problem is None:
            pkg = entry_point_package(ep)
            if obj.name in _BUILTIN:
                problem = (f"plugin {pkg} registers controller {obj.name!r}, which {BUILTIN_PACKAGE} already "
                           f"provides (a clash: {BUILTIN_PACKAGE}'s {obj.name!r} is used, {pkg}'s is skipped)")
            else:
                have = found.setdefault(obj.name, [])
                other = next((p for c, p in have if set(c.characters) & set(obj.characters)), None)
                if other is not None:
                    problem = (f"plugin {pkg} registers controller {obj.name!r}, which plugin {other} already "
                               f"provides for the same character (a clash: {other}'s is used, {pkg}'s is skipped)")
                else:
                    have.append((obj, pkg))
        if problem is not None:
            problems.append(problem)
    for p in problems:
        LOG.warning("warning: %s", p)
    return {n: v for n, v in found.items() if v}, tuple(problems)


def rescan_plugins() -> None:
    """Forget the plugin scan (after installing or removing a plugin in this process)."""
    _scan.cache_clear()


def plugin_problems() -> list[str]:
    """One line per plugin controller that was skipped, and why."""
    return list(_scan()[1])


def skipped_plugin(name: str, problems: list[str]) -> str | None:
    """The problem line of a skipped plugin entry point named ``name`` (said on its first use), or None."""
    return next((p for p in problems if f": entry point {name} = " in p), None)


def registry() -> dict[str, list[Entry]]:
    """name -> [(class, providing package), ...] (one entry per supported character set)."""
    out = {n: [(c, BUILTIN_PACKAGE) for c in (cs if isinstance(cs, list) else [cs])] for n, cs in _BUILTIN.items()}
    for n, entries in _scan()[0].items():
        out.setdefault(n, []).extend(entries)
    return out


def names(kind: str | None = None) -> list[str]:
    return sorted(n for n, entries in registry().items()
                  if kind is None or any(kind in c.characters for c, _ in entries))


def pool_names(kind: str) -> list[str]:
    """The default pool of a character kind: ``names(kind)`` less the controllers that join a pool only when
    a scenario (or ``--pool +NAME``) names them (``default_pool = False``: the learned policies)."""
    return [n for n in names(kind) if getattr(get_class(n, kind), "default_pool", True)]


def check_kind(kind: str) -> None:
    """KeyError naming the valid character kinds (and the closest one) unless ``kind`` is one."""
    from stuntman.characters import KINDS

    if kind not in KINDS:
        raise KeyError(unknown("character", kind, KINDS))


def lookup(name: str, kind: str | None = None) -> Entry:
    """The implementation of ``name`` for character ``kind`` (or the only/first one if kind is None)."""
    reg = registry()
    if name not in reg:
        broken = skipped_plugin(name, plugin_problems())
        raise KeyError(f"controller {name!r} is not available: {broken}" if broken else unknown("controller", name, reg))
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
