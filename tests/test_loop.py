"""The one control loop (``stuntman.sim.loop``) and the constants defined once (``stuntman.sim.constants``)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

from stuntman.sim import constants as K
from stuntman.sim.loop import Stepper
from stuntman.sim.world import CharacterConfig, World


def test_constants_match_the_model_and_each_other():
    w = World([CharacterConfig("terminator2d")])
    assert np.array_equal(w.model.opt.gravity, [0.0, 0.0, -K.GRAVITY])
    assert w.model.opt.timestep == K.TIMESTEP_S
    assert K.PHYSICS_STEPS_PER_TICK * K.TIMESTEP_S == K.CONTROL_DT_S
    assert K.STEPS_PER_RECORD * K.RECORDS_PER_TICK == K.PHYSICS_STEPS_PER_TICK


def test_scenarios_and_episodes_tick_through_the_stepper(monkeypatch):
    import stuntman
    from stuntman.learn.episode import PerturbationBounds, PerturbedStart

    calls = {"act": 0, "advance": 0}
    act, advance = Stepper.act, Stepper.advance

    def counting_act(self, *a, **k):
        calls["act"] += 1
        return act(self, *a, **k)

    def counting_advance(self, *a, **k):
        calls["advance"] += 1
        return advance(self, *a, **k)

    monkeypatch.setattr(Stepper, "act", counting_act)
    monkeypatch.setattr(Stepper, "advance", counting_advance)
    r = stuntman.run("stand-2d", seed=0, write=False, duration=0.2)
    n = int(round(0.2 / K.CONTROL_DT_S))
    assert r.ok and calls == {"act": n + 1, "advance": n}  # the last tick samples but does not step
    assert len(r.trajectory["time"]) == K.RECORDS_PER_TICK * n + 1
    calls.update(act=0, advance=0)
    ps = PerturbedStart("balance", "terminator2d", np.random.default_rng(0), PerturbationBounds(duration_s=0.1))
    assert calls == {"act": 5, "advance": 5} and not ps.unstable
    assert abs(ps.s.t - 0.1) < 1e-9


def test_the_loop_modules_do_not_import_render():
    code = ("import sys, stuntman.sim.loop, stuntman.scenarios.runner, stuntman.learn.episode\n"
            "import stuntman.scenarios.runner as r\n"
            "r.run('stand-2d', write=False, duration=0.1)\n"
            "print(sorted(m for m in sys.modules if m.startswith('stuntman.render')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_audit_peak_torque_ratio_is_the_largest_force_over_limit_seen():
    from stuntman.scenarios.runner import Session

    s = Session("stand-2d", seed=0, write=False, duration=0.5)
    ch = s.world.characters[0]
    peak = 0.0
    while s.tick():
        f = s.d.actuator_force[ch.act_slice]
        # the audit's definition: f * (1 / limit) in the force's direction, the largest over the run
        peak = max(peak, float(np.max(np.maximum(f * (1.0 / ch.torque_limit_hi), f * (-1.0 / ch.torque_limit_lo)))))
    assert peak > 0.0
    assert s.audit.peak_ratio[ch.name] == peak  # bit for bit: the running max/min gives the same number
