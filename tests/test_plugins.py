"""Third-party controllers and scenarios through entry points: the example plugin in examples/."""

from __future__ import annotations

import json
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "stuntman-crouch"


def _installed() -> bool:
    try:
        metadata.distribution("stuntman-crouch")
        return True
    except metadata.PackageNotFoundError:
        return False


@pytest.fixture(scope="module")
def plugin():
    was_installed = _installed()
    if not was_installed:
        r = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "-e", str(EXAMPLE)],
                           capture_output=True, text=True)
        if r.returncode != 0:
            pytest.fail(f"could not install the example plugin: {r.stderr[-2000:]}")
    yield
    if not was_installed:
        subprocess.run([sys.executable, "-m", "pip", "uninstall", "-q", "-y", "stuntman-crouch"], capture_output=True)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "stuntman.cli", *args], capture_output=True, text=True, timeout=300)


def test_plugin_is_listed_with_its_package(plugin):
    r = _cli("list", "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    ctrl = {c["name"]: c for c in data["controllers"]}
    assert ctrl["crouch"]["package"] == "stuntman-crouch" and ctrl["balance"]["package"] == "stuntman"
    scen = {s["name"]: s for s in data["scenarios"]}
    assert scen["crouch-demo"]["package"] == "stuntman-crouch"


def test_supervisor_chooses_the_plugin_controller(plugin, tmp_path):
    r = _cli("run", "crouch-demo", "--out", str(tmp_path / "r"))
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    c0 = summary["characters"]["c0"]
    assert c0["sequence"] == ["balance", "crouch"]
    assert c0["audit"]["clean"]
    events = [json.loads(x) for x in (tmp_path / "r" / "events.jsonl").read_text().splitlines()]
    act = [e for e in events if e["event"] == "activate" and e["controller"] == "crouch"]
    assert act and act[0]["reason"] == "command crouch" and act[0]["scores"]["crouch"] > act[0]["scores"]["balance"]
    assert any(e["event"] == "success" and e["controller"] == "crouch" for e in events)  # it reached the squat
    assert c0["final"]["pelvis_height"] < 0.85 and not c0["final"]["lying"]
