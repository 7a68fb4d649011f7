"""Human-motion figures measured from a run's record (issue 15): pure functions on arrays and events.

Everything here reads what a run recorded - the event log, the 100 Hz trajectory (``qpos``) and the loads
audit's 100 Hz contact forces per body part (``Run.loads["force_bw_<c>"]``, body weights, from MuJoCo's
contact sensors) - never a controller's internal state. Body positions and orientations are recomputed
from ``qpos`` with ``mj_kinematics`` on a scratch ``MjData`` (``replay_bodies``).

Contracts (times in s, lengths in m, angles in deg, forces in body weights):

* ``time_to_success(events, start_controller, end_controller)``: from ``start_controller``'s first
  activation (or a given ``t_start_s``) to ``end_controller``'s first ``success`` event after it; ``None``
  when either never happens.
* ``debounce(t, on)``: a contact signal with lifts shorter than ``SWING_MIN_S`` (bounces) filled.
* ``touchdowns(t, on)``: the samples where a contact signal goes from off to on.
* ``stance_peaks(t, on, force)``: the peak force of each complete stance.
* ``gait_figures(t, on_l, on_r, ...)``: cadence (touchdowns per s over the span from the first to the last
  touchdown), double-support fraction (share of that span with both feet loaded), step length and width
  (successive touchdown positions of alternate feet, along / across the walking direction).
* ``runs_of(t, mask, min_s)``: the maximal runs of ``True`` lasting at least ``min_s`` (start, duration).
* ``pitch_deg(up, heading)``: the trunk's forward pitch (its up axis leaning towards ``heading``, +).
* ``tilt_deg(up)``: the trunk's angle from vertical, unsigned.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

CONTACT_ON_BW = 0.05  # a body part is "on the ground" above this load (a force plate's ~35 N threshold)
FLIGHT_MIN_S = 0.02  # a flight phase lasts at least two 100 Hz samples (shorter: a contact flicker)
SWING_MIN_S = 0.1  # a foot off the ground for less than this did not swing: a bounce, not a step


def time_to_success(events: list[dict], start_controller: str, end_controller: str = "balance",
                    character: str | None = None, t_start_s: float | None = None) -> float | None:
    """Seconds from ``start_controller``'s first activation (or ``t_start_s``) to ``end_controller``'s
    first success after it; ``None`` if the start or the success never happens."""
    evs = [e for e in events if character is None or e.get("character") in (None, character)]
    t0 = t_start_s
    if t0 is None:
        t0 = next((e["t"] for e in evs if e["event"] == "activate" and e["controller"] == start_controller), None)
    if t0 is None:
        return None
    t1 = next((e["t"] for e in evs if e["event"] == "success" and e["controller"] == end_controller
               and e["t"] >= t0), None)
    return None if t1 is None else float(t1 - t0)


def debounce(t: np.ndarray, on: np.ndarray, min_off_s: float = SWING_MIN_S) -> np.ndarray:
    """``on`` with every gap (a run of False between two True samples) shorter than ``min_off_s`` filled:
    a foot that bounces off the floor for a few ms has not lifted."""
    on = np.asarray(on, bool).copy()
    idx = np.flatnonzero(on)
    if len(idx) < 2:
        return on
    t = np.asarray(t, float)
    for a, b in zip(idx[:-1], idx[1:]):
        if b - a > 1 and t[b] - t[a + 1] < min_off_s:
            on[a + 1:b] = True
    return on


def touchdowns(t: np.ndarray, on: np.ndarray) -> np.ndarray:
    """Indices where ``on`` switches from False to True (the first sample is not a touchdown)."""
    on = np.asarray(on, bool)
    return np.flatnonzero(~on[:-1] & on[1:]) + 1


def stance_peaks(t: np.ndarray, on: np.ndarray, force: np.ndarray) -> np.ndarray:
    """The largest ``force`` in each complete stance (a run of ``on`` that starts with a touchdown and
    ends with a lift-off inside the record)."""
    m = np.concatenate([[0], np.asarray(on, int), [0]])
    edges = np.flatnonzero(np.diff(m))
    n = len(on)
    return np.array([float(np.max(force[a:b])) for a, b in zip(edges[::2], edges[1::2]) if a > 0 and b < n])


def runs_of(t: np.ndarray, mask: np.ndarray, min_s: float = FLIGHT_MIN_S) -> list[tuple[float, float]]:
    """(start time, duration) of every maximal run of ``mask`` lasting at least ``min_s`` (duration counts
    the samples in the run times the sample spacing)."""
    t = np.asarray(t, float)
    m = np.concatenate([[0], np.asarray(mask, int), [0]])
    edges = np.flatnonzero(np.diff(m))
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    out = []
    for a, b in zip(edges[::2], edges[1::2]):
        dur = (b - a) * dt
        if dur >= min_s - 1e-9:
            out.append((float(t[a]), float(dur)))
    return out


def gait_figures(t: np.ndarray, on_l: np.ndarray, on_r: np.ndarray, foot_l: np.ndarray | None = None,
                 foot_r: np.ndarray | None = None, heading: np.ndarray | None = None) -> dict:
    """Cadence (steps/s), double-support fraction and (with foot positions (N, 3) and a unit horizontal
    ``heading``) mean step length and width from two foot-contact signals sampled at ``t``.

    Both signals are first ``debounce``d (gaps under ``SWING_MIN_S`` filled). A step is a touchdown of
    either foot; cadence = (steps - 1) / (last - first touchdown time). Double
    support = share of the samples in that span with both feet on. Step length: the distance along
    ``heading`` between a foot's touchdown position and the other foot's previous one; width: the same
    across ``heading`` (absolute). ``None`` where fewer than 3 steps were taken."""
    t = np.asarray(t, float)
    on_l, on_r = debounce(t, on_l), debounce(t, on_r)
    steps = sorted([(int(i), "l") for i in touchdowns(t, on_l)] + [(int(i), "r") for i in touchdowns(t, on_r)])
    out = {"steps": len(steps), "cadence_steps_s": None, "double_support": None, "step_length_m": None,
           "step_width_m": None}
    if len(steps) < 3:
        return out
    i0, i1 = steps[0][0], steps[-1][0]
    out["cadence_steps_s"] = (len(steps) - 1) / float(t[i1] - t[i0])
    out["double_support"] = float(np.mean(on_l[i0:i1] & on_r[i0:i1]))
    if foot_l is not None and heading is not None:
        h = np.asarray(heading, float)[:2]
        h = h / np.linalg.norm(h)
        side = np.array([-h[1], h[0]])
        pos = {"l": np.asarray(foot_l)[:, :2], "r": np.asarray(foot_r)[:, :2]}
        lengths, widths = [], []
        for (ia, sa), (ib, sb) in zip(steps[:-1], steps[1:]):
            if sa == sb:
                continue  # two touchdowns of the same foot (a shuffle or a bounce): not a step
            dp = pos[sb][ib] - pos[sa][ia]
            lengths.append(float(dp @ h))
            widths.append(abs(float(dp @ side)))
        if lengths:
            out["step_length_m"] = float(np.mean(lengths))
            out["step_width_m"] = float(np.mean(widths))
    return out


def pitch_deg(up: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Forward pitch (deg, + = leaning towards ``heading``) of the unit up axes ``up`` (N, 3)."""
    up = np.asarray(up, float)
    h = np.asarray(heading, float)[:2]
    h = h / np.linalg.norm(h)
    return np.degrees(np.arctan2(up[:, :2] @ h, up[:, 2]))


def tilt_deg(up: np.ndarray) -> np.ndarray:
    """Angle (deg) of the unit up axes ``up`` (N, 3) from vertical."""
    return np.degrees(np.arccos(np.clip(np.asarray(up, float)[:, 2], -1.0, 1.0)))


def heading_of(xy_start: np.ndarray, xy_end: np.ndarray) -> np.ndarray:
    """Unit horizontal direction from ``xy_start`` to ``xy_end`` (x axis if they coincide)."""
    d = np.asarray(xy_end, float)[:2] - np.asarray(xy_start, float)[:2]
    n = float(np.linalg.norm(d))
    return np.array([1.0, 0.0]) if n < 1e-9 else d / n


def replay_bodies(model, qpos: np.ndarray, bodies: list[str]) -> dict[str, dict[str, np.ndarray]]:
    """World position ``pos`` (N, 3) and unit axes ``x``, ``z`` (N, 3) of the named bodies, recomputed from
    the recorded ``qpos`` (N, nq) with ``mj_kinematics`` (scratch data; the model is not touched)."""
    d = mujoco.MjData(model)
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in bodies]
    if min(ids) < 0:
        raise KeyError(f"unknown body in {bodies}")
    n = len(qpos)
    out = {b: {"pos": np.zeros((n, 3)), "x": np.zeros((n, 3)), "z": np.zeros((n, 3))} for b in bodies}
    for i in range(n):
        d.qpos[:] = qpos[i]
        mujoco.mj_kinematics(model, d)
        for b, k in zip(bodies, ids):
            R = d.xmat[k]
            out[b]["pos"][i] = d.xpos[k]
            out[b]["x"][i] = R[0::3]
            out[b]["z"][i] = R[2::3]
    return out


def speed_before(t: np.ndarray, pos: np.ndarray, index: int, window_s: float = 0.02) -> float:
    """Mean speed (m/s) of a point over the ``window_s`` before sample ``index`` (its impact speed)."""
    t = np.asarray(t, float)
    j = int(np.searchsorted(t, t[index] - window_s - 1e-9))
    j = min(j, index - 1)
    if j < 0:
        return math.nan
    return float(np.linalg.norm(pos[index] - pos[j]) / (t[index] - t[j]))
