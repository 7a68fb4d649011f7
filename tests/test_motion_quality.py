"""The measuring functions of benchmarks/motion_quality.py (stuntman.sim.motion_metrics) on synthetic cases
with known answers, and the figures of one short recorded run (the prone get-up's start)."""

from __future__ import annotations

import numpy as np
import pytest

from stuntman.sim import motion_metrics as M

DT = 0.01


def _gait(cadence: float, double_support: float, duration_s: float = 6.0, bounce_at: float | None = None):
    """Two foot-contact signals of an ideal walk: ``cadence`` steps/s, each foot on for a share
    (1 + double_support) / 2 of its stride, the right foot half a stride behind the left."""
    t = np.arange(0.0, duration_s, DT)
    stride = 2.0 / cadence
    duty = (1.0 + double_support) / 2.0
    ph_l = (t / stride) % 1.0
    ph_r = (t / stride + 0.5) % 1.0
    on_l, on_r = ph_l < duty, ph_r < duty
    if bounce_at is not None:  # a 20 ms bounce in the middle of a left stance
        i = int(bounce_at / DT)
        on_l[i:i + 2] = False
    return t, on_l, on_r


@pytest.mark.parametrize("cadence,ds", [(1.9, 0.22), (2.8, 0.06), (1.2, 0.4)])
def test_cadence_and_double_support_of_a_known_contact_sequence(cadence, ds):
    t, on_l, on_r = _gait(cadence, ds)
    g = M.gait_figures(t, on_l, on_r)
    assert g["cadence_steps_s"] == pytest.approx(cadence, rel=0.03)
    assert g["double_support"] == pytest.approx(ds, abs=0.02)


def test_a_bounce_is_not_a_step():
    t, on_l, on_r = _gait(2.0, 0.2)
    stance_mid = 0.3  # the left foot is on from 0 to 0.6 s of each 1 s stride
    bounced = M.gait_figures(t, on_l.copy(), on_r, None)
    t2, on_l2, on_r2 = _gait(2.0, 0.2, bounce_at=stance_mid + 2.0)
    assert (~on_l2 & on_l).sum() == 2  # the synthetic bounce is there
    g = M.gait_figures(t2, on_l2, on_r2)
    assert g["steps"] == bounced["steps"]
    assert g["cadence_steps_s"] == pytest.approx(bounced["cadence_steps_s"])


def test_step_length_and_width_from_foot_positions():
    t, on_l, on_r = _gait(2.0, 0.2)
    v, half_width = 1.3, 0.05
    # each foot stays where it touched down; it moves (in swing) to one step ahead of the other foot
    x = np.zeros((2, len(t)))
    for k, on in enumerate((on_l, on_r)):
        td = M.touchdowns(t, on)
        for i in td:
            x[k, i:] = v * t[i]  # where the body is at touchdown
    heading = np.array([np.cos(0.3), np.sin(0.3), 0.0])
    side = np.array([-heading[1], heading[0], 0.0])
    foot_l = x[0][:, None] * heading + half_width * side
    foot_r = x[1][:, None] * heading - half_width * side
    g = M.gait_figures(t, on_l, on_r, foot_l, foot_r, heading)
    assert g["step_length_m"] == pytest.approx(v / 2.0, rel=0.03)  # speed / cadence
    assert g["step_width_m"] == pytest.approx(2 * half_width, abs=1e-9)


def test_time_to_success_from_a_known_event_list():
    ev = [{"t": 0.0, "event": "activate", "controller": "balance"},
          {"t": 0.1, "event": "success", "controller": "balance"},
          {"t": 2.0, "event": "push", "controller": ""},
          {"t": 3.5, "event": "activate", "controller": "prone-to-standing"},
          {"t": 8.0, "event": "success", "controller": "prone-to-standing"},
          {"t": 8.0, "event": "activate", "controller": "balance"},
          {"t": 8.4, "event": "success", "controller": "balance"}]
    assert M.time_to_success(ev, "prone-to-standing") == pytest.approx(4.9)  # not balance's earlier success
    assert M.time_to_success(ev, "rollover") is None
    assert M.time_to_success(ev[:-1], "prone-to-standing") is None
    assert M.time_to_success(ev, "", t_start_s=2.0) == pytest.approx(6.4)


def test_flight_phases_and_their_durations():
    t = np.arange(0.0, 3.0, DT)
    air = np.zeros(len(t), bool)
    air[100:115] = True  # a 0.15 s hop
    air[200] = True  # a one-sample contact flicker: not a flight
    fl = M.runs_of(t, air)
    assert len(fl) == 1
    assert fl[0][0] == pytest.approx(1.0) and fl[0][1] == pytest.approx(0.15)


def test_pitch_sign_and_tilt():
    a = np.radians(14.0)
    up = np.array([[np.sin(a), 0.0, np.cos(a)], [0.0, np.sin(a), np.cos(a)]])
    p = M.pitch_deg(up, np.array([1.0, 0.0]))
    assert p[0] == pytest.approx(14.0) and p[1] == pytest.approx(0.0, abs=1e-9)
    assert M.pitch_deg(up[:1], np.array([-1.0, 0.0]))[0] == pytest.approx(-14.0)
    assert M.tilt_deg(up) == pytest.approx([14.0, 14.0])


def test_stance_peaks_and_impact_speed():
    t = np.arange(0.0, 1.0, DT)
    on = np.zeros(len(t), bool)
    on[10:30] = on[50:70] = on[90:] = True  # the last stance is not complete
    f = np.where(on, 1.0, 0.0)
    f[20], f[60], f[95] = 1.2, 1.4, 9.0
    assert M.stance_peaks(t, on, f) == pytest.approx([1.2, 1.4])
    pos = np.zeros((len(t), 3))
    pos[:, 2] = 1.0 - 3.0 * t  # falling at 3 m/s
    assert M.speed_before(t, pos, 50) == pytest.approx(3.0)


def test_recorded_walk_figures_are_consistent():
    """A short recorded walk-3d: the measured speed equals step length x cadence (the figures come from
    independent signals: the COM, the foot positions, the foot contact forces)."""
    import importlib.util
    import sys
    from pathlib import Path

    import stuntman

    spec = importlib.util.spec_from_file_location(
        "motion_quality", Path(__file__).resolve().parents[1] / "benchmarks" / "motion_quality.py")
    mq = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("motion_quality", mq)  # dataclasses look their module up
    spec.loader.exec_module(sys.modules["motion_quality"])
    mq = sys.modules["motion_quality"]
    r = stuntman.run("walk-3d", seed=0, write=False, duration=7.0)
    f = mq.walk_figures(r, 1.8)
    assert f["steps"] >= 6
    assert f["speed"] == pytest.approx(f["step_length_m"] * f["cadence_steps_s"], rel=0.15)
    assert 0.0 < f["double_support"] < 0.6
    assert f["peak_foot_bw"] >= f["step_peak_bw"] >= 0.9  # a stance carries at least the body's weight
