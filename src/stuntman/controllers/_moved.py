"""The controller modules' former names (before the skill-family layout), kept importable.

``import stuntman.controllers.balance`` (a plugin written against the flat layout, a bundle manifest's
``class.module``) resolves to the module's new place, ``stuntman.controllers.standing.balance``: the same
module object, so its classes are the registered ones. Three former modules share their name with a family
package (``stepping``, ``falling``, ``chair``); those packages forward attribute look-ups to their planar
module (``from stuntman.controllers.falling import FallParams`` keeps working; see ``forward``).
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import types

PACKAGE = "stuntman.controllers"
MOVED = {  # former module under stuntman.controllers -> its module now
    "balance": "standing.balance", "stand": "standing.stand", "default": "standing.default",
    "stepping": "stepping.planar", "step3d": "stepping.protective_step",
    "falling": "falling.planar", "fall3d": "falling.fall_skeleton",
    "getup3d": "getup.prone_to_standing",
    "kneeling": "getup.kneeling", "kneel_supine": "getup.kneel_from_back",
    "chair": "chair.planar", "chair3d": "chair.skeleton", "_chair_common": "chair.common",
    "walk": "gait.walk_planar", "walk3d": "gait.walk_skeleton", "_gait_common": "gait.common",
    "kip3d": "stunts.kip", "stunts3d": "stunts.plunge_and_roll", "tackle3d": "stunts.tackle",
    "policy": "learned.policy_balance",
}
GETUP3D_PARTS = ("getup.common", "getup.rollover", "getup.prone_to_standing", "getup.supine_to_standing")
GETUP3D_CLASSES = {"Rollover": "getup.rollover", "SupineToStanding": "getup.supine_to_standing",
                   "ProneToStanding": "getup.prone_to_standing", "ProneToAllFours": "getup.prone_to_standing"}


def current_class_path(module: str, qualname: str) -> tuple[str, str]:
    """Where a controller class named by its former module and qualname (a bundle manifest's ``class``) lives
    now; any other pair unchanged. A table look-up: nothing named in the pair is imported."""
    if not isinstance(module, str):
        return module, qualname
    if module == f"{PACKAGE}.getup3d" and qualname in GETUP3D_CLASSES:
        return f"{PACKAGE}.{GETUP3D_CLASSES[qualname]}", qualname
    return current_module(module), qualname


def current_module(name: str) -> str:
    """The module's dotted name now, for a former one (``stuntman.controllers.balance`` ->
    ``stuntman.controllers.standing.balance``); any other name unchanged. ``stepping``, ``falling`` and
    ``chair`` map to their planar modules: callers pass the module names of classes, never of packages."""
    prefix = PACKAGE + "."
    if isinstance(name, str) and name.startswith(prefix) and name[len(prefix):] in MOVED:
        return prefix + MOVED[name[len(prefix):]]
    return name


class _Alias(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds a former module name (not one that is a package now) and loads it as its new module (``getup3d``:
    a module holding the names of the four modules it was split into)."""

    def find_spec(self, fullname, path=None, target=None):
        prefix = PACKAGE + "."
        if not fullname.startswith(prefix):
            return None
        old = fullname[len(prefix):]
        if old not in MOVED or old.split(".")[0] in ("stepping", "falling", "chair"):
            return None
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec):
        if spec.name == f"{PACKAGE}.getup3d":  # split into four modules: a module that holds all their names
            module = types.ModuleType(spec.name, "Former name of the modules of stuntman.controllers.getup.")
            for part in GETUP3D_PARTS:
                src = importlib.import_module(f"{PACKAGE}.{part}")
                module.__dict__.update({k: v for k, v in vars(src).items() if not k.startswith("__")})
            return module
        return importlib.import_module(current_module(spec.name))

    def exec_module(self, module):
        pass  # the new module is already executed


def install() -> None:
    """Put the alias finder on ``sys.meta_path`` once (idempotent)."""
    if not any(isinstance(f, _Alias) for f in sys.meta_path):
        sys.meta_path.append(_Alias())


def forward(package: str, name: str):
    """Attribute ``name`` of the planar module that the family ``package`` replaced (``stepping``,
    ``falling``, ``chair``): a module-level ``__getattr__`` of those packages calls this."""
    old = package.rsplit(".", 1)[-1]
    module = importlib.import_module(current_module(f"{PACKAGE}.{old}"))
    try:
        return getattr(module, name)
    except AttributeError:
        raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
