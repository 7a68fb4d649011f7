"""docs/writing-a-controller.md does what it says: every command line in it runs, exactly as written, and
its step-2 code block is the example plugin's controller (the code ``stuntman evaluate crouch`` measures)."""

from __future__ import annotations

import dataclasses
import json
import os
import re
import shutil
import subprocess
import zipfile
import sys
from importlib import metadata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
GUIDE = ROOT / "docs" / "writing-a-controller.md"
EXAMPLE = ROOT / "examples" / "stuntman-crouch"
BIN = Path(sys.executable).parent  # the venv's stuntman and pip
MIN_EVALUATE_RATE = 0.8  # the guide reports 46/50 on skeleton3d (seed 0)


def _blocks(lang: str) -> list[str]:
    return re.findall(rf"^```{lang}\n(.*?)^```", GUIDE.read_text(), re.S | re.M)


def command_lines() -> list[str]:
    """Every command line of the guide's shell blocks (comments after ``#`` are part of the line: the shell
    ignores them)."""
    return [ln for b in _blocks("sh") for ln in b.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]


def test_the_guide_has_the_commands_and_the_step_2_code_is_the_plugin_controller():
    lines = command_lines()
    assert len(lines) >= 12 and all(ln.split()[0] in ("stuntman", "pip") for ln in lines), lines
    assert any("--pool +crouch" in ln for ln in lines)
    code = _blocks("python")[0]
    assert code == (EXAMPLE / "stuntman_crouch" / "crouch.py").read_text()


def _installed() -> bool:
    try:
        metadata.distribution("stuntman-crouch")
        return True
    except metadata.PackageNotFoundError:
        return False


@pytest.mark.slow
def test_every_command_line_in_the_guide_runs_as_written(tmp_path):
    from stuntman.render import gl_available

    if not gl_available():
        pytest.skip("no OpenGL context for the guide's --video (set MUJOCO_GL=egl, install Mesa EGL)")
    work = tmp_path / "work"
    # "from the repository's root", without writing into it: a copy of the example plugin, so that what the
    # guide writes into the plugin's folder (its tuned params file) lands in the copy
    shutil.copytree(EXAMPLE, work / "examples" / EXAMPLE.name,
                    ignore=shutil.ignore_patterns("*.egg-info", "__pycache__", "build"))
    env = dict(os.environ, PATH=f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}", MUJOCO_GL="egl",
               STUNTMAN_HOME=str(tmp_path / "home"))
    # the copy, not the repository's example, must be the plugin the commands import (a PYTHONPATH entry
    # naming the real example would shadow it and the guide's tune step would write into the repository)
    env["PYTHONPATH"] = os.pathsep.join(p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep)
                                        if p and Path(p).resolve() != EXAMPLE.resolve())
    was_installed = _installed()
    real_params = EXAMPLE / "stuntman_crouch" / "params" / "crouch.json"
    had_params = real_params.exists()
    out = {}
    try:
        for line in command_lines():
            r = subprocess.run(line, shell=True, cwd=work, env=env, capture_output=True, text=True, timeout=600)
            assert r.returncode == 0, (line, r.stdout[-3000:], r.stderr[-3000:])
            assert "Traceback" not in r.stderr, (line, r.stderr[-3000:])
            out[line.split("#")[0].strip()] = r.stdout
    finally:  # leave the venv as it was (an editable install from the real path if it had one)
        pip = [sys.executable, "-m", "pip", "-q"]
        if was_installed:
            subprocess.run(pip + ["install", "--no-deps", "-e", str(EXAMPLE)], capture_output=True)
        else:
            subprocess.run(pip + ["uninstall", "-y", "stuntman-crouch"], capture_output=True)

    def output(prefix: str) -> str:
        return next(v for k, v in out.items() if k.startswith(prefix))

    # what the guide's comments and text say each command shows
    assert re.search(r"^\s+crouch\s+\[stuntman-crouch\]", output("stuntman list"), re.M)
    assert "R(q_t):command==crouch" in output("stuntman describe crouch")
    assert "c0: balance -> crouch;" in output("stuntman run stand-3d --pool +crouch")
    demo = work / "runs" / "crouch"
    summary = json.loads((demo / "summary.json").read_text())
    assert summary["characters"]["c0"]["sequence"] == ["balance", "crouch"] and (demo / "video.mp4").stat().st_size
    assert "-> crouch" in output("stuntman explain runs/crouch --t 1.0")
    m = re.search(r"crouch\s+skeleton3d\s+(\d+)/(\d+)", output("stuntman evaluate crouch"))
    assert m and int(m.group(1)) / int(m.group(2)) >= MIN_EVALUATE_RATE, output("stuntman evaluate crouch")
    # "tune it": the plugin's params file, beside its module, with its provenance; crouch runs with it from
    # then on (the evaluate after it) and the bundle carries it
    from stuntman.control.params import PROVENANCE_KEYS

    tuned = work / "examples" / EXAMPLE.name / "stuntman_crouch" / "params" / "crouch.json"
    assert real_params.exists() == had_params  # nothing written into the repository's example
    doc = json.loads(tuned.read_text())
    assert doc["controller"] == "crouch" and doc["params_class"] == "CrouchParams"
    prov = doc["provenance"]
    assert all(prov[k] for k in PROVENANCE_KEYS) and prov["command"].startswith("stuntman tune crouch --spec")
    assert prov["distribution"]["vary"]["height_range_m"] == [1.55, 1.95] and prov["budget"]["episodes"] == 16
    tuned_eval = output("stuntman evaluate crouch --character skeleton3d --trials 10")
    assert re.search(r"crouch\s+skeleton3d\s+\d+/10", tuned_eval) and "bodies and floors drawn" in tuned_eval
    with zipfile.ZipFile(work / "crouch.zip") as z:
        shipped = json.loads(z.read("bundle.json"))["parameters"]
    assert shipped["params_class"] == "CrouchParams" and shipped["provenance"] == prov
    assert (work / "models" / "crouch.skops").is_file() and (work / "crouch.zip").is_file()
    assert (tmp_path / "home" / "bundles" / "crouch").is_dir()  # imported into the bundle store


def test_the_plugin_controller_takes_its_params_and_keeps_its_params_file_beside_its_module(monkeypatch):
    # imported from the example folder itself (installed or not: the guide test uninstalls what it installed)
    monkeypatch.syspath_prepend(str(EXAMPLE))
    from stuntman.control.params import PARAMS_DIR, ParamsError, params_path
    from stuntman.controllers import registry as creg
    from stuntman.sim.world import CharacterConfig, World

    import stuntman_crouch
    from stuntman_crouch.crouch import Crouch as cls

    assert cls.params_cls.__name__ == "CrouchParams" and cls.params_cls().crouch_tol_rad == 0.15

    assert params_path(cls) == Path(stuntman_crouch.__file__).resolve().parent / "params" / "crouch.json"
    assert params_path(creg.get_class("balance", "skeleton3d")).parent == PARAMS_DIR  # stuntman's own: unchanged
    with pytest.raises(ParamsError, match="valid: .*crouch_tol_rad"):
        cls.params_cls().replace(crouch_tol=0.2)
    info = World([CharacterConfig("skeleton3d", "c0")]).characters[0].info
    loose = cls(info, params={"crouch_tol_rad": 0.3, "lowering_s": 2.0})
    assert "posture(crouch)<0.3rad" in str(loose.post) and "posture(crouch)<0.15rad" in str(cls.post)
    assert loose.params.lowering_s == 2.0 and cls(info).params == cls.default_params()
    # the spec the plugin ships names real fields of its params (load_spec, which also needs the plugin
    # registered, runs in the guide test above through `stuntman tune`)
    spec = json.loads((EXAMPLE / "stuntman_crouch" / "specs" / "crouch-3d.json").read_text())
    fields = {f.name for f in dataclasses.fields(cls.params_cls)}
    assert spec["controller"] == cls.name and "lowering_s" in spec["fields"] and set(spec["fields"]) <= fields
    assert "vary" in spec["distribution"]
