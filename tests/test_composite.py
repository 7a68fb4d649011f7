"""The composite ``stand`` (balance + protective stepping) is usable anywhere a controller is."""

from __future__ import annotations

import stuntman
from stuntman.scenarios.base import Scenario
from stuntman.sim.world import CharacterConfig


def _run(script, seed=0):
    sc = Scenario(name="stand-composite", description="x", characters=[CharacterConfig("terminator2d", "c0")],
                  duration_s=4.0, pools={"c0": ["stand", "default"]}, script=script)
    return stuntman.run(sc, seed=seed, write=False)


def test_composite_is_one_controller_to_the_supervisor():
    r = _run(["1.0 push 60 forward 0.2"])
    assert r.sequence() == ["stand"]
    kinds = [(e["event"], e["controller"]) for e in r.events]
    assert ("activate", "stand") in kinds and ("activate", "stand/balance") in kinds
    assert kinds.index(("activate", "stand")) < kinds.index(("activate", "stand/balance"))
    assert r.summary["characters"]["c0"]["final"]["standing"]


def test_composite_switches_children_on_a_push_that_needs_a_step():
    r = _run(["1.0 push 200 back 0.2"])
    assert r.sequence()[0] == "stand"
    kinds = [(e["event"], e["controller"]) for e in r.events]
    assert ("failure", "stand/balance") in kinds and ("activate", "stand/stand-to-step") in kinds
    assert r.summary["characters"]["c0"]["audit"]["clean"]
