"""The controllers' layout (issue 11 item 5): one folder per skill family, names that find files, imports
that point one way, and the modules' former flat names still importable."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

import stuntman.controllers as pkg
from stuntman.controllers import _moved
from stuntman.controllers import registry as creg

ROOT = Path(pkg.__file__).resolve().parent
SOURCES = sorted(p for p in ROOT.rglob("*.py"))


def _imports(path: Path):
    """(module, [names]) of every ``from X import ...`` and ``import X`` in a file (also inside functions)."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            yield node.module, [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, []


def test_every_builtin_controller_lives_in_a_family_folder_and_its_file_is_reported():
    flat = []
    for name, entries in creg.registry().items():
        for cls, pkg_name in entries:
            if pkg_name != creg.BUILTIN_PACKAGE:
                continue
            f = creg.source_file(cls)
            parts = f.split("/")
            if len(parts) != 3 or parts[0] != "controllers":
                flat.append((name, f))
            assert (ROOT.parent / f).is_file(), (name, f)
            family_doc = importlib.import_module(cls.__module__.rsplit(".", 1)[0]).__doc__ or ""
            assert f"``{name}``" in family_doc and f"``{parts[-1]}``" in family_doc, (name, f)  # the table
    assert not flat, flat


def test_discovery_is_recursive_and_skips_private_and_common_modules():
    mods = creg.controller_modules()
    assert "stuntman.controllers.getup.rollover" in mods and "stuntman.controllers.standing.balance" in mods
    assert not [m for m in mods if m.rsplit(".", 1)[-1] in ("common", "registry") or "._" in m]
    # every family's controllers are found
    families = {m.split(".")[2] for m in mods}
    assert {"standing", "stepping", "falling", "getup", "chair", "gait", "stunts", "learned"} <= families


def test_no_private_imports_across_controller_files_and_no_controllers_to_learn():
    bad = []
    for path in SOURCES:
        for module, names in _imports(path):
            if module.startswith("stuntman.learn"):
                bad.append((path.name, module))
            if module.startswith("stuntman.controllers") and module != "stuntman.controllers._moved":
                bad += [(path.relative_to(ROOT).as_posix(), f"{module}.{n}") for n in names
                        if n.startswith("_") and n != "_moved"]  # (_moved: the package's alias table)
    assert not bad, bad


@pytest.mark.parametrize("old", sorted(_moved.MOVED))
def test_former_module_names_resolve_to_the_same_classes(old):
    mod = importlib.import_module(f"stuntman.controllers.{old}")
    new = importlib.import_module(_moved.current_module(f"stuntman.controllers.{old}"))
    public = [k for k, v in vars(new).items() if isinstance(v, type) and v.__module__ == new.__name__]
    assert public and all(getattr(mod, k) is getattr(new, k) for k in public)


def test_former_getup3d_holds_the_four_modules_names_and_bundles_map_its_classes():
    from stuntman.controllers.getup3d import ProneToStanding, Rollover, SupineToStanding, supine_config
    from stuntman.controllers.getup.rollover import supine_config as sc

    assert sc is supine_config
    for cls in (ProneToStanding, Rollover, SupineToStanding):
        assert creg.current_class_path("stuntman.controllers.getup3d", cls.__qualname__) == (
            cls.__module__, cls.__qualname__)
    assert creg.current_class_path("stuntman.controllers.balance", "Balance") == (
        "stuntman.controllers.standing.balance", "Balance")
    assert creg.current_class_path("elsewhere.mod", "X") == ("elsewhere.mod", "X")  # others unchanged
