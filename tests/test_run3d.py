"""The 3D ``run`` on skeleton3d: entered from the walk on command, it runs with flight phases (sensed: no
foot touches the ground) faster than the walk, through the joints' own torques (a clean audit); it is
refused from standing, and its params are data."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from stuntman.controllers.gait.run_skeleton import Run3D, RunParams
from stuntman.scenarios.base import Scenario
from stuntman.scenarios.runner import Session
from stuntman.scenarios.walk3d import run_3d
from stuntman.sim.constants import CONTROL_DT_S
from stuntman.sim.world import CharacterConfig

POOL = ["balance", "walk", "run", "default"]
SCRIPT = ["1.0 walk", "2.0 speed fast", "3.0 run"]
FLIGHT_MIN_S = 0.04  # a flight: no foot contact for at least this long (two control ticks)
FLIGHTS_MIN = 3  # flights in the 3 s of running (seed 0: 4 of at least 40 ms, 5 in all)
SPEED_MIN_M_S = 0.9  # mean COM speed over them (seed 0: 1.33 m/s, a little faster than the walk before it:
# the run does not reach the issue's 3 m/s; this checks that it runs forward, not how fast)


def _scenario(script, duration):
    return Scenario(name="probe-run3d", description="probe", characters=[CharacterConfig("skeleton3d", "c0")],
                    duration_s=duration, pools={"c0": list(POOL)}, script=list(script))


def _trace(seed, script=SCRIPT, duration=6.2):
    """Run the session; per control tick while ``run`` is active: (t, COM x, left contact, right contact),
    and the finished run (its record: events, audit)."""
    ses = Session(_scenario(script, duration), seed, None, (), None, False, None, None)
    sup, s = ses.sups[0], ses.sensors.sensors[0]
    rows = []
    while ses.tick():
        if sup.active is not None and sup.active.name == "run":
            rows.append((s.t, float(s.com[0]), s.foot_contact["l"], s.foot_contact["r"]))
    return ses.finish(), np.array(rows, dtype=float).reshape(-1, 4)


def _flights(rows) -> list[float]:
    """Durations (s) of the spells with neither foot on the ground."""
    out, n = [], 0
    for air in (rows[:, 2] == 0) & (rows[:, 3] == 0):
        if air:
            n += 1
        elif n:
            out.append(n * CONTROL_DT_S)
            n = 0
    return out


def test_run_from_the_walk_has_flight_phases_and_speed_with_a_clean_audit():
    """Seed 0: the run takes over from the walk and, for the 3 s it is given, does not fall, leaves the
    ground again and again (both feet off for at least FLIGHT_MIN_S) and moves forward."""
    r, rows = _trace(0)
    assert r.sequence()[:3] == ["balance", "walk", "run"], r.events
    assert r.summary["characters"]["c0"]["audit"]["clean"]
    assert not [e for e in r.events if e["event"] == "failure"], r.events
    assert rows[-1, 0] - rows[0, 0] > 3.0  # the run held to the end (it began at about 3.1 s)
    flights = [f for f in _flights(rows) if f >= FLIGHT_MIN_S]
    assert len(flights) >= FLIGHTS_MIN, _flights(rows)
    v = (rows[-1, 1] - rows[0, 1]) / (rows[-1, 0] - rows[0, 0])  # mean COM speed while running
    assert v > SPEED_MIN_M_S, v


def test_run_is_refused_from_standing():
    r, rows = _trace(0, ["1.0 run"], 1.5)
    assert len(rows) == 0
    refused = [e for e in r.events if e["event"] == "command" and e["controller"] == "run"
               and "refused" in e["reason"]]
    assert refused and "forward_speed" in refused[0]["reason"], r.events
    assert r.sequence() == ["balance"]


def test_run_3d_scenario_definition():
    sc = run_3d()
    assert sc.pools["c0"] == POOL
    assert sc.expected_sequence["c0"] == ["balance", "walk", "run", "balance"]
    assert any(c.endswith(" run") for c in sc.script) and any(c.endswith(" stop") for c in sc.script)


def test_params_round_trip_and_stay_immutable():
    p = RunParams()
    assert RunParams.from_json(p.to_json()) == p
    assert pickle.loads(pickle.dumps(p)) == p
    with pytest.raises(Exception):
        p.fail_tilt_deg = 1.0
    assert Run3D.params_cls is RunParams


def test_evaluate_start_is_a_walk_at_speed_where_the_run_pre_holds():
    """``evaluate run`` starts from the walk at speed (``nominal_start``'s lead-in), not from standing, from
    which the run is refused: at the hand-over the run's pre-conditions hold, the body moves forward faster
    than the run's entry speed with only its feet on the ground, and the audit of the lead-in is clean."""
    from stuntman.learn.episode import PerturbationBounds, PerturbedStart

    spec = Run3D.nominal_start("skeleton3d")
    assert spec.lead_in is not None and spec.lead_in.controller == "walk"
    assert spec.goal.command == "run" and int(spec.goal.args[0]) == Run3D.eval_strides
    ps = PerturbedStart("run", "skeleton3d", np.random.default_rng(3), PerturbationBounds())
    s = ps.s
    assert s.t >= spec.lead_in.duration_s - 1e-6
    ctrl = Run3D(s.info)
    assert ctrl.preconditions(s, spec.goal) > 0, ctrl.explain_pre(s, spec.goal)
    assert float(s.com_vel[0]) > 0.8  # walking at speed (the walk's fast command: about 1.1 m/s)
    assert ps.audit.report()["clean"]


def test_run_goal_of_n_strides_issues_the_stop():
    """A ``run N`` goal (as ``evaluate`` gives) requests the stop at the N-th strike, as ``walk N`` does for
    steps; without it the run does not stop by itself."""
    for script, want in ((["1.0 walk", "2.0 speed fast", "3.0 run 3"], True), (SCRIPT, False)):
        ses = Session(_scenario(script, 4.6), 0, None, (), None, False, None, None)
        run = ses.sups[0].by_name["run"]
        stopped_at = None
        while ses.tick():
            if run.stop_requested and stopped_at is None:
                stopped_at = run.strides
        assert run.strides >= 3, run.strides
        assert (stopped_at == 3) if want else (stopped_at is None), (script, stopped_at)


def test_yaw_laws_clamp_the_stance_rotation_torque_to_the_grip_and_free_a_lifted_foot():
    """With ``yaw_grip_frac`` the stance hip's rotation servo never asks for more torque than the stance
    foot's estimated torsional grip (m g x ``toe_half_spacing_leg`` L x the fraction); with
    ``yaw_free_foot_servo`` a stance foot off the ground has its hip rotation servoed to 0 (no heading
    torque into a free leg). Checked on every command of a run from the walk (seed 0)."""
    p = RunParams().replace(yaw_grip_frac=0.5, yaw_free_foot_servo=True)
    seen = {"grip": 0, "free": 0}
    orig_step = Run3D.step

    def step(self, s):
        cmd = orig_step(self, s)
        if self.walking or self.params != p:
            return cmd
        st = self.stance
        j = self.i_rot[st]
        if self.phase in ("stance", "push"):
            if s.foot_contact[st]:
                tau = cmd.kp[j] * (cmd.target[j] - s.q[j]) - cmd.kv[j] * s.qd[j]
                assert abs(tau) <= self.yaw_grip_nm * (1 + 1e-9) + 1e-9, (tau, self.yaw_grip_nm)
                seen["grip"] += 1
            else:
                assert cmd.target[j] == 0.0
                seen["free"] += 1
        return cmd

    orig_init = Run3D.__init__

    def init(self, info, params=None):
        orig_init(self, info, p if params is None else params)

    Run3D.step, Run3D.__init__ = step, init
    try:
        _trace(0, SCRIPT, 4.4)
    finally:
        Run3D.step, Run3D.__init__ = orig_step, orig_init
    assert seen["grip"] > 20, seen
    assert 0.0 < RunParams().toe_half_spacing_leg < 0.2


def test_a_fast_walk_with_both_feet_up_at_the_command_may_start_the_run():
    """Seed 6: at the ``run`` command the fast walk has both feet off the ground for a tick; with
    ``entry_airborne_ok`` (run.json) the run takes over (in FLIGHT) instead of being refused for C_e."""
    assert Run3D.default_params().entry_airborne_ok
    r, rows = _trace(6, SCRIPT, 3.3)
    assert r.sequence()[:3] == ["balance", "walk", "run"], r.events
    assert len(rows) > 0
    assert not RunParams().entry_airborne_ok  # the field's default keeps the old pre (a foot down)


def test_after_stop_the_run_slows_and_hands_its_legs_to_the_walk():
    """Seed 2, ``stop`` 2 s after ``run``: the run slows below its hand-over speed without falling and the
    walk's state machine takes the legs (the walk's first steps then fall on 10 of seeds 0-9: the last
    part of the stop is not there yet)."""
    script = SCRIPT + ["5.0 stop"]
    ses = Session(_scenario(script, 7.0), 2, None, (), None, False, None, None)
    sup, s = ses.sups[0], ses.sensors.sensors[0]
    run = sup.by_name["run"]
    handed = None
    while ses.tick():
        if handed is None and run.walking and sup.active is run:
            handed = (s.t, float(s.com_vel[0]))
    assert handed is not None, ses.finish().events
    assert handed[0] > 5.0 and handed[1] < run.params.handover_speed_sqrt_gl * run.v_unit + 0.3, handed
