"""Third-party controllers and scenarios through entry points: the example plugin in examples/."""

from __future__ import annotations

import json
import os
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


# --- broken plugins: real distributions (dist-info with entry_points.txt) on the path of a subprocess --------
BROKEN = {
    # distribution name: (module source, {group: {entry point name: value}})
    "stuntman-raises": ("raise RuntimeError('this plugin is broken on purpose')\n",
                        {"stuntman.controllers": {"boom": "stuntman_raises:Boom"}}),
    "stuntman-missing": ("X = 1\n", {"stuntman.controllers": {"ghost": "stuntman_missing:NoSuchController"},
                                     "stuntman.scenarios": {"ghost-demo": "stuntman_missing:no_such_factory"}}),
    "stuntman-notaclass": ("def crouch2(info):\n    return None\nVALUE = 42\n",
                           {"stuntman.controllers": {"crouch2": "stuntman_notaclass:crouch2"},
                            "stuntman.scenarios": {"number": "stuntman_notaclass:VALUE"}}),
    "stuntman-clash": ("from stuntman.controllers.standing.default import Default\n"
                       "from stuntman.scenarios.stand import stand_2d\n\n\n"
                       "class Balance(Default):\n    name = 'balance'\n\n\n"
                       "def fig1():\n    return stand_2d()\n",
                       {"stuntman.controllers": {"balance": "stuntman_clash:Balance"},
                        "stuntman.scenarios": {"fig1": "stuntman_clash:fig1"}}),
}


@pytest.fixture(scope="module")
def broken_path(tmp_path_factory):
    root = tmp_path_factory.mktemp("broken-plugins")
    for dist, (source, groups) in BROKEN.items():
        module = dist.replace("-", "_")
        (root / f"{module}.py").write_text(source)
        info = root / f"{module}-0.1.dist-info"
        info.mkdir()
        (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 0.1\n")
        (info / "entry_points.txt").write_text("".join(
            f"[{group}]\n" + "".join(f"{k} = {v}\n" for k, v in eps.items()) + "\n" for group, eps in groups.items()))
    return root


def _cli_with(path, *args):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(path), *filter(None, [os.environ.get("PYTHONPATH")])]))
    return subprocess.run([sys.executable, "-m", "stuntman.cli", *args], capture_output=True, text=True,
                          timeout=300, env=env)


def _ours(lines) -> list[str]:
    """The lines about this test's broken plugins (other plugins may be installed beside them)."""
    return [ln for ln in lines if any(f"plugin {dist}" in ln for dist in BROKEN)]


EXPECTED_PROBLEMS = [  # (distribution, words in its one line)
    ("stuntman-raises", "failed to load (RuntimeError: this plugin is broken on purpose)"),
    ("stuntman-missing", "failed to load (AttributeError"),
    ("stuntman-notaclass", "is not a Controller class (it is a function)"),
    ("stuntman-notaclass", "is not a scenario factory"),
    ("stuntman-clash", "registers controller 'balance', which stuntman already provides"),
    ("stuntman-clash", "registers scenario 'fig1', which stuntman already provides"),
]


def test_broken_plugins_are_reported_in_one_line_each_and_skipped(broken_path):
    r = _cli_with(broken_path, "list")
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr + r.stdout
    listed = _ours(r.stdout.split("plugin problems (skipped):", 1)[1].strip().splitlines())
    warned = _ours(ln for ln in r.stderr.splitlines() if ln.strip())
    assert len(listed) == len(warned) == 7, (listed, warned)  # stuntman-missing has two broken entry points
    for dist, words in EXPECTED_PROBLEMS:
        assert any(dist in ln and words in ln for ln in listed), (dist, words, listed)
        assert any(ln.startswith("warning: plugin") and dist in ln and words in ln for ln in warned)
    clash = next(ln for ln in listed if "'balance'" in ln)
    assert "stuntman-clash" in clash and "stuntman's 'balance' is used" in clash  # names both packages
    ctrl = {ln.split()[0]: ln for ln in r.stdout.split("controllers:")[1].split("scenarios:")[0].splitlines()
            if ln.strip()}
    assert "[stuntman]" in ctrl["balance"] and "boom" not in ctrl and "crouch2" not in ctrl
    data = json.loads(_cli_with(broken_path, "list", "--json").stdout)
    assert len(_ours(data["plugin_problems"])) == 7
    assert {c["package"] for c in data["controllers"] if c["name"] == "balance"} == {"stuntman"}
    assert {s["package"] for s in data["scenarios"] if s["name"] == "fig1"} == {"stuntman"}


def test_a_run_works_beside_broken_plugins_and_reports_them_on_first_use(broken_path, tmp_path):
    r = _cli_with(broken_path, "run", "stand-2d", "--duration", "0.3", "--out", str(tmp_path / "r"))
    assert r.returncode == 0, r.stderr
    warned = _ours(ln for ln in r.stderr.splitlines() if ln.strip())
    assert len(warned) == 7 and all(ln.startswith("warning: plugin ") for ln in warned), warned
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert summary["characters"]["c0"]["sequence"] == ["balance"]  # stuntman's balance, not the clash
    for args, words in ((["run", "ghost-demo"], "scenario 'ghost-demo' is not available: plugin stuntman-missing"),
                        (["run", "stand-2d", "--pool", "+boom"], "controller 'boom' is not available: plugin "
                                                                 "stuntman-raises: entry point boom = ")):
        r = _cli_with(broken_path, *args, "--out", str(tmp_path / "bad"))
        errors = [ln for ln in r.stderr.splitlines() if ln.startswith("error: ")]
        assert r.returncode == 2 and len(errors) == 1 and words in errors[0], r.stderr  # named on first use
        assert not (tmp_path / "bad").exists()
    r = _cli_with(broken_path, "run", "fig1", "--duration", "0.2", "--out", str(tmp_path / "f"))
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "f" / "summary.json").read_text())["characters"]["c0"]["kind"] == "skeleton3d"


def test_the_plugin_scan_is_cached(monkeypatch):
    """registry() is called often during a run: entry points are scanned once per process."""
    from stuntman.controllers import registry as creg
    from stuntman.scenarios import registry as sreg

    calls = []
    real = creg.metadata.entry_points

    def counting(**kw):
        calls.append(kw.get("group"))
        return real(**kw)

    monkeypatch.setattr(creg.metadata, "entry_points", counting)
    creg.rescan_plugins()
    sreg.rescan_plugins()
    try:
        for _ in range(5):
            creg.registry()
            creg.names("skeleton3d")
            sreg.registry()
        assert calls == ["stuntman.controllers", "stuntman.scenarios"]
    finally:
        monkeypatch.undo()
        creg.rescan_plugins()
        sreg.rescan_plugins()
