"""``walk-turn`` over seeds, and the 3D walk's ``speed`` commands: what the turn and speed laws reach.

    python benchmarks/walk_turn.py                    # walk-turn, seeds 0-4
    python benchmarks/walk_turn.py --seeds 0 1 2 --speeds slow normal fast

Per ``walk-turn`` seed: the controller sequence, standing at the end, the heading error (deg) at each
command that follows a turn (the mean heading over the two steps before it: what the walk reached for
the previous one), the heading error at the hand-over to balance (walk's success) and at the end
(standing; balance holds no heading, and a twisted stance can creep round on the soft contacts by a
degree or two a second), the mean COM speed while walking, and the time the 90 deg turn took (the
heading within ``HEADING_TOL_DEG`` of 90). Per ``--speeds`` name and seed: ``1.0 walk``,
``3.0 speed NAME``, ``14.0 stop`` on flat ground; the mean COM speed over 7-14 s, cadence, step
length and mean trunk pitch (deg, + forward), the sequence and standing.
The post-condition of walk-turn (``scenarios.walk3d``) is printed as ok/FAIL per seed.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from stuntman.controllers.gait.walk_skeleton import trunk_angles
from stuntman.scenarios import walk3d as W
from stuntman.scenarios.base import Scenario
from stuntman.scenarios.runner import Session
from stuntman.sim.world import CharacterConfig


def _drive(sc: Scenario, seed: int):
    """Run ``sc``; (session, walk controller, samples of (t, heading rad, com x, com y, trunk pitch rad))."""
    ses = Session(sc, seed, None, (), None, False, None, None)
    sup = ses.sups[0]
    rec = []
    while ses.tick():
        s = ses.sensors.sensors[0]
        rec.append((s.t, s.heading, float(s.com[0]), float(s.com[1]), trunk_angles(s)[0]))
    return ses, sup.by_name["walk"], np.array(rec)


def heading_before(rec: np.ndarray, t: float, window_s: float = 0.72) -> float:
    """The mean heading (deg; circular mean) over the ``window_s`` before ``t`` (two steps: the pelvis
    yaws a few degrees with each step)."""
    m = (rec[:, 0] >= t - window_s) & (rec[:, 0] < t)
    h = rec[m, 1]
    return math.degrees(math.atan2(np.sin(h).mean(), np.cos(h).mean()))


def err_deg(a: float, b: float) -> float:
    return math.degrees(math.remainder(math.radians(a - b), 2 * math.pi))


def walk_turn_row(seed: int) -> dict:
    """The figures of one walk-turn run (see the module docstring)."""
    ses, walk, rec = _drive(W.walk_turn(), seed)
    r = ses.finish()
    final = r.summary["characters"]["c0"]["final"]
    e_left = err_deg(heading_before(rec, W.TURN_BACK_T_S), 90.0)
    e_back = err_deg(heading_before(rec, W.TURN_STOP_T_S), 0.0)
    e_final = err_deg(math.degrees(rec[-1, 1]), 0.0)
    handover = [e["t"] for e in r.events if e["event"] == "success" and e["controller"] == "walk"]
    e_hand = (err_deg(math.degrees(rec[min(np.searchsorted(rec[:, 0], handover[0]), len(rec) - 1), 1]), 0.0)
              if handover else float("nan"))
    m = (rec[:, 0] >= W.TURN_LEFT_T_S) & (rec[:, 0] < W.TURN_BACK_T_S)
    near = np.nonzero(np.abs(np.degrees(rec[m, 1]) - 90.0) < W.HEADING_TOL_DEG)[0]
    t_turn = rec[m][near[0], 0] - W.TURN_LEFT_T_S if len(near) else float("nan")
    w = (rec[:, 0] >= W.WALK_T_S + 2.0) & (rec[:, 0] < W.TURN_STOP_T_S)
    d = np.hypot(np.diff(rec[w, 2]), np.diff(rec[w, 3])).sum()
    speed = d / (rec[w, 0][-1] - rec[w, 0][0])
    seq = r.sequence()
    ok = (seq == ["balance", "walk", "balance"] and final["standing"] and abs(e_left) <= W.HEADING_TOL_DEG
          and abs(e_back) <= W.HEADING_TOL_DEG and abs(e_final) <= W.FINAL_HEADING_TOL_DEG)
    return {"seed": seed, "sequence": seq, "standing": final["standing"], "err_90": e_left, "err_0": e_back,
            "err_final": e_final, "err_handover": e_hand, "speed": speed, "t_turn90": t_turn, "ok": ok}


def speed_row(name: str, seed: int) -> dict:
    sc = Scenario(name="walk-speed", description="walk, a speed command, stop",
                  characters=[CharacterConfig("skeleton3d", "c0")], duration_s=21.0,
                  pools={"c0": ["balance", "walk", "default"]},
                  script=["1.0 walk", f"3.0 speed {name}", "14.0 stop"])
    ses, walk, rec = _drive(sc, seed)
    r = ses.finish()
    i0, i1 = np.searchsorted(rec[:, 0], 7.0), np.searchsorted(rec[:, 0], 14.0) - 1
    v = math.hypot(rec[i1, 2] - rec[i0, 2], rec[i1, 3] - rec[i0, 3]) / (rec[i1, 0] - rec[i0, 0])
    st = np.array(walk.strike_times)
    st = st[(st > 7.0) & (st < 14.0)]
    cadence = (len(st) - 1) / (st[-1] - st[0]) if len(st) > 2 else float("nan")
    return {"name": name, "seed": seed, "target": walk.params.speed_targets_m_s[name], "speed": v,
            "cadence": cadence, "step": v / cadence, "pitch_deg": math.degrees(rec[i0:i1, 4].mean()),
            "sequence": r.sequence(),
            "standing": r.summary["characters"]["c0"]["final"]["standing"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--speeds", nargs="*", default=[], help="speed names to measure (slow, normal, fast)")
    ap.add_argument("--no-turn", action="store_true", help="skip walk-turn")
    a = ap.parse_args()
    if not a.no_turn:
        print(f"walk-turn: turn 90 at {W.TURN_LEFT_T_S:g} s, turn 0 at {W.TURN_BACK_T_S:g} s, stop at "
              f"{W.TURN_STOP_T_S:g} s; heading errors in deg (walking: tol {W.HEADING_TOL_DEG:g}; final "
              f"standing: tol {W.FINAL_HEADING_TOL_DEG:g})")
        print(f"{'seed':>4} {'sequence':<28} {'stand':>5} {'err@90':>7} {'err@0':>7} {'hand':>7} {'final':>7} "
              f"{'v m/s':>6} {'t90 s':>6}  post")
        rows = []
        for seed in a.seeds:
            x = walk_turn_row(seed)
            rows.append(x)
            print(f"{seed:>4} {' > '.join(x['sequence']):<28} {str(x['standing']):>5} {x['err_90']:7.1f} "
                  f"{x['err_0']:7.1f} {x['err_handover']:7.1f} {x['err_final']:7.1f} {x['speed']:6.2f} {x['t_turn90']:6.2f}  "
                  f"{'ok' if x['ok'] else 'FAIL'}", flush=True)
        print(f"walk-turn post-condition: {sum(x['ok'] for x in rows)}/{len(rows)}; mean |final error| "
              f"{np.mean([abs(x['err_final']) for x in rows]):.1f} deg")
    if a.speeds:
        print(f"{'speed':>6} {'seed':>4} {'target':>6} {'v m/s':>6} {'steps/s':>7} {'step m':>6} {'trunk':>5} "
              f"{'stand':>5}  sequence")
        for name in a.speeds:
            for seed in a.seeds:
                x = speed_row(name, seed)
                print(f"{name:>6} {seed:>4} {x['target']:6.2f} {x['speed']:6.2f} {x['cadence']:7.2f} "
                      f"{x['step']:6.2f} {x['pitch_deg']:5.1f} {str(x['standing']):>5}  {' > '.join(x['sequence'])}",
                      flush=True)


if __name__ == "__main__":
    main()
