"""Whole-scenario tests: the run record, the audit, determinism, instability handling."""

from __future__ import annotations

import json

import numpy as np
import pytest

import stuntman
from stuntman.control.controller import Command, Controller
from stuntman.controllers import registry as creg
from stuntman.scenarios import registry as sr
from stuntman.scenarios.base import Scenario
from stuntman.sim.record import read_events
from stuntman.sim.world import CharacterConfig

EVENT_KEYS = {"t", "character", "event", "controller", "scores", "reason"}
EVENT_KINDS = {"activate", "success", "failure", "command", "push", "preempt"}


@pytest.fixture(scope="module", params=["stand-3d", "stand-2d"])
def stand_run(request, tmp_path_factory):
    out = tmp_path_factory.mktemp(request.param) / "run"
    return stuntman.run(request.param, seed=0, out=out)


def test_stand_record_files_and_fields(stand_run):
    out = stand_run.out_dir
    for f in ("events.jsonl", "summary.json", "trajectory.npz", "model.xml", "timeline.png"):
        assert (out / f).is_file() and (out / f).stat().st_size > 0, f
    summary = json.loads((out / "summary.json").read_text())
    for k in ("scenario", "seed", "sim_time", "wall_time", "steps", "characters"):
        assert k in summary
    c0 = summary["characters"]["c0"]
    scenario = sr.get(summary["scenario"])
    assert c0["sequence"] == scenario.expected_sequence["c0"]
    assert {"standing", "head_height"} <= set(c0["final"])
    events = read_events(out / "events.jsonl")
    assert events == stand_run.events
    for e in events:
        assert EVENT_KEYS <= set(e) and e["event"] in EVENT_KINDS
    kinds = [e["event"] for e in events]
    assert kinds.count("push") == 2
    assert "failure" in kinds and kinds.index("failure") > [i for i, k in enumerate(kinds) if k == "push"][1]
    activations = [e for e in events if e["event"] == "activate"]
    assert all(set(a["scores"]) == set(scenario.pools["c0"]) for a in activations)
    data = np.load(out / "trajectory.npz")
    t = data["time"]
    assert np.all(np.diff(t) > 0) and 1.0 / np.median(np.diff(t)) >= 60.0
    assert data["qpos"].shape == (len(t), stand_run.world.model.nq)
    import mujoco
    m = mujoco.MjModel.from_xml_string((out / "model.xml").read_text())
    assert m.nq == stand_run.world.model.nq and m.nu == stand_run.world.model.nu


def test_stand_audit_clean_and_physical_outcome(stand_run):
    c0 = stand_run.summary["characters"]["c0"]
    a = c0["audit"]
    assert a["clean"], a
    assert a["external_force_outside_perturbations"] == 0.0
    assert a["state_writes"] == 0 and a["model_changes"] == [] and a["warnings"] == {}
    assert 0.0 < a["peak_torque_ratio"] <= 1.0 + 1e-9
    if "prone-to-standing" in c0["sequence"]:  # stand-3d: knocked down, it gets back up and balances
        assert c0["final"]["standing"] and c0["sequence"][-1] == "balance"
        assert any(e["event"] == "activate" and e["controller"] == "fall" for e in stand_run.events)
    else:  # stand-2d: the large push really knocked it down: it ends on the ground, at rest
        assert not c0["final"]["standing"] and c0["final"]["lying"] and c0["final"]["head_height"] < 0.5
    # the small push was absorbed: balance was still active right after it, and failed only after the big one
    pushes = [e["t"] for e in stand_run.events if e["event"] == "push"]
    failure = next(e["t"] for e in stand_run.events if e["event"] == "failure")
    assert pushes[0] < pushes[1] <= failure


def test_determinism_same_seed_same_trajectory():
    a = stuntman.run("stand-3d", seed=4, write=False, duration=7.0)
    b = stuntman.run("stand-3d", seed=4, write=False, duration=7.0)
    assert np.array_equal(a.trajectory["qpos"], b.trajectory["qpos"])
    assert np.array_equal(a.trajectory["qvel"], b.trajectory["qvel"])
    assert [(e["t"], e["event"], e["controller"]) for e in a.events] == \
        [(e["t"], e["event"], e["controller"]) for e in b.events]
    c = stuntman.run("stand-3d", seed=5, write=False, duration=7.0)
    assert not np.array_equal(a.trajectory["qpos"], c.trajectory["qpos"])


def test_existing_output_dir_is_never_overwritten(tmp_path):
    out = tmp_path / "r"
    out.mkdir()
    (out / "mine.txt").write_text("precious")
    with pytest.raises(ValueError, match="exists and is not empty"):
        stuntman.run("stand-2d", out=out, duration=0.1)
    assert (out / "mine.txt").read_text() == "precious"


# --- the audit must catch cheating ------------------------------------------------------------------
class _Cheat(Controller):
    """Balances, and additionally cheats in the way selected by the class attribute ``how``."""

    name = "cheat"
    weight = 20
    how = ""
    data = None
    model = None

    def __init__(self, info):
        super().__init__(info)
        self._inner = creg.make("balance", info)

    def step(self, s):
        d, m = type(self).data, type(self).model
        if s.t > 0.5 and d is not None:
            if self.how == "xfrc":
                d.xfrc_applied[1, 2] = 50.0  # a hidden upward assist on the pelvis
            elif self.how == "qvel":
                d.qvel[0] *= 0.5  # damping the root by hand
            elif self.how == "mass":
                m.body_mass[1] *= 0.9
            elif self.how == "nan":
                return Command("pd", np.full(self.info.nu, np.nan), self._inner.kp, self._inner.kv)
        return self._inner.step(s)


def _cheat_run(how, monkeypatch, tmp_path=None):
    import stuntman.scenarios.runner as runner_mod

    monkeypatch.setitem(creg._BUILTIN, "cheat", [_Cheat])
    monkeypatch.setattr(_Cheat, "how", how)
    orig_world = runner_mod.World

    def world_factory(*a, **k):
        w = orig_world(*a, **k)
        _Cheat.data, _Cheat.model = w.data, w.model
        return w

    monkeypatch.setattr(runner_mod, "World", world_factory)
    sc = Scenario(name="cheat", description="x", characters=[CharacterConfig("terminator2d", "c0")],
                  duration_s=1.0, pools={"c0": ["cheat", "default"]})
    return stuntman.run(sc, out=tmp_path, write=tmp_path is not None)


@pytest.mark.parametrize("how,field", [("xfrc", "external_force_outside_perturbations"),
                                       ("qvel", "state_writes"), ("mass", "model_changes")])
def test_audit_catches_cheating(how, field, monkeypatch):
    honest = _cheat_run("", monkeypatch)
    assert honest.summary["characters"]["c0"]["audit"]["clean"]
    r = _cheat_run(how, monkeypatch)
    a = r.summary["characters"]["c0"]["audit"]
    assert not a["clean"]
    assert a[field], a


def test_unstable_run_stops_cleanly_and_keeps_its_record(monkeypatch, tmp_path):
    r = _cheat_run("nan", monkeypatch, tmp_path / "unstable")
    assert r.status == "unstable" and not r.ok
    s = json.loads((r.out_dir / "summary.json").read_text())
    assert s["status"] == "unstable" and "BADCTRL" in s["reason"]
    assert 0.5 <= s["sim_time"] < 1.0
    data = np.load(r.out_dir / "trajectory.npz")
    assert len(data["time"]) > 10 and np.all(np.isfinite(data["qpos"]))
    assert read_events(r.out_dir / "events.jsonl")[0]["event"] == "activate"
