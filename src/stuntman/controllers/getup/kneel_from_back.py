"""Getting up from lying on the back to kneeling on the planar ``terminator2d``: ``kneel-from-back``.

The paper's LyingOnBackToKneel (Table 1). A planar body cannot turn over sideways, and the forward route
(tucked sit -> over the feet) is statically out of reach (with 20 deg of ankle dorsiflexion the COM stays
about 0.33 m behind the ankles), so the controller rolls over backwards: the legs swing up over the chest,
the body rolls back onto the shoulders and up into a brief headstand on head and hands, the hands planted
beside the head pushing the floor so the hips pass over it (without the push the roll stalls in a "candle"
on the head), and the legs come down beyond the head onto the shins. It comes down prone, lets the body
settle softly on the belly until the prone ``kneel``'s (``stuntman.controllers.getup.kneeling.Kneel``)
pre-condition holds, and then hands the push-up, tuck and rise to an internal ``Kneel`` instance (composition,
no copy), so the kneeling end state is exactly the one ``kneel-to-stand`` is built to take over.

Known framework issue (not fixable here): ``Sensors.root_pitch`` is the raw, unwrapped root hinge angle.
After the backward roll it reads about -360 deg plus the pitch, and ``kneel-to-stand-lunge`` (which sets
hip targets from ``s.root_pitch``) stalls in its swing phase. This controller itself only uses the
*change* of the pelvis pitch (unwrapped here), so it works either way; with ``root_pitch`` wrapped to
(-pi, pi] in ``SensorSuite.update`` the chain kneel-from-back -> kneel-to-stand -> balance succeeds.

Source: paper Table 1 (LyingOnBackToKneel), Fig. 4, section 6.1 (getting-up controllers whose
post-conditions feed the next controller's pre-conditions).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from stuntman.control import conditions as C
from stuntman.control.controller import Command, Controller, GainRow, Goal, StartSpec, gain_vectors, torque_target
from stuntman.control.kinematics import Planar2D
from stuntman.control.params import FrozenMap, Params
from stuntman.control.phases import PhaseMachine
from stuntman.controllers.getup.common import body_touches
from stuntman.controllers.getup.kneeling import Kneel, nothing_in_the_way
from stuntman.sim.constants import CONTROL_DT_S
from stuntman.sim.perturb import PerturbationBounds



@dataclasses.dataclass(frozen=True)
class KneelFromBackParams(Params):
    """Tunables of ``kneel-from-back`` (the rise uses ``kneel``'s own params). Defaults: the values it was
    written and tested with."""

    # --- poses (degrees; joints not listed are 0) -----------------------------------------------------
    # Lying on the back at rest: arms along the trunk, elbows a little bent, feet relaxed (pointed a little).
    supine_lying_deg: FrozenMap = FrozenMap({"elbow_flexion": 10.0, "ankle_dorsiflexion": -20.0})
    # "swing": the half-bent legs swing up over the chest (hips fully flexed), the trunk curls, chin to chest,
    # the arms reach up beside the head.
    swing_deg: FrozenMap = FrozenMap({"waist_flexion": 88.5, "neck_flexion": 45.0, "shoulder_flexion": 40.4,
                                      "elbow_flexion": 85.5, "hip_flexion": 125.0, "knee_flexion": 75.5,
                                      "ankle_dorsiflexion": -40.0})
    # "roll": over the shoulders; the hips open and the legs extend up over the head (headstand), the hands are
    # planted beside the head (shoulders flexed about 90 deg relative to the trunk, elbows almost straight) and push.
    roll_deg: FrozenMap = FrozenMap({"waist_flexion": 82.1, "neck_flexion": 45.0, "shoulder_flexion": 91.6,
                                     "elbow_flexion": 15.4, "hip_flexion": 52.2, "knee_flexion": 15.6,
                                     "ankle_dorsiflexion": -40.0})
    # "land": the knees fold and the waist stays curled so the shins land beyond the head (the head lifts).
    land_deg: FrozenMap = FrozenMap({"waist_flexion": 64.2, "neck_flexion": 0.0, "shoulder_flexion": 91.6,
                                     "elbow_flexion": 15.4, "hip_flexion": 40.0, "knee_flexion": 86.1,
                                     "ankle_dorsiflexion": -40.0})
    # "settle": soft servos toward kneel's push-up pose (its hands_deg) and with its soft gains
    settle_deg: FrozenMap = FrozenMap({"ankle_dorsiflexion": -40.0, "elbow_flexion": 145.0, "shoulder_flexion": -60.0})

    # --- gains (per N m of strength) ------------------------------------------------------------------
    stiff_gains: tuple[GainRow, ...] = (GainRow("*", 4.0, 0.15),)  # the roll
    settle_gains: tuple[GainRow, ...] = (GainRow("*", 1.0, 0.10),)  # the landing settle (kneel's soft gains)

    # --- the roll (numbers from a random search over perturbed starts, once benchmarks/kneel_supine_search.py,
    # now the tuning spec kneel-from-back) -------------------------------------------------------------
    swing_rate_rad_s: float = 3.8  # joint targets move toward swing_deg at this rate (the legs swing up)
    roll_rate_rad_s: float = 6.8  # ... toward roll_deg / land_deg at this rate
    roll_at_deg: float = 156.8  # pelvis rotated this far backward from standing (supine = 90): start the roll phase
    land_at_deg: float = 197.1  # ... this far (past inverted, 180): open the hips, fold the knees
    roll_push_fx_n: float = 314.3  # hand force on the body while the hands touch in "roll" (x: along the roll)
    roll_push_fz_n: float = 247.2  # ... and up (both hands together; shoulder/elbow torques by J^T)
    land_push_fz_n: float = 97.0  # in "land": the hands keep pushing up a little
    landed_min_deg: float = 230.0  # landed: rotated past this (prone is 270) ...
    landed_com_speed_m_s: float = 0.2  # ... prone, with the COM slower than this: settle, then the rise
    # --- safeguards and failure tests -----------------------------------------------------------------
    swing_max_s: float = 2.0  # each phase of the roll must end within this (s)
    roll_max_s: float = 1.5
    land_max_s: float = 2.5
    settle_max_s: float = 2.0
    rolled_back_deg: float = 60.0  # rotation fell this far back from its peak before landing: rolled back onto the back
    # the roll itself peaks near 1.9 m/s; faster, the body is thrown, not rolling
    fail_com_speed_m_s: float = 2.6
    supine_pelvis_max_m: float = 0.35  # lying: pelvis below this
    clear_radius_m: float = 1.5  # no prop within this of the pelvis (as kneel)
    # pre-condition sampling (paper 4.2.2): shoves along the floor and posture offsets large enough that
    # sampled starts give both outcomes
    sampling_force_max_n: float = 1500.0
    sampling_duration_s: float = 0.3
    sampling_target_offset_rad: float = 0.3


def _lying_supine(s, pelvis_max_m: float) -> bool:
    return s.orientation == "supine" and s.pelvis_height < pelvis_max_m and s.lying


def conditions(p: KneelFromBackParams) -> tuple[C.Condition, C.Condition]:
    """(pre, perf_controlled) of ``kneel-from-back`` for params ``p`` (its post-condition is ``kneel``'s; an
    instance builds the rest of its performance test from its phase)."""
    lying_supine = C.Condition(f"lying_supine(pelvis<{p.supine_pelvis_max_m:g}m)", "C_e",
                               lambda s, g: _lying_supine(s, p.supine_pelvis_max_m))
    pre = nothing_in_the_way(p.clear_radius_m) & lying_supine & C.at_rest()
    perf_controlled = C.Condition(f"|com_vel|<{p.fail_com_speed_m_s:g}m/s", "C_b",
                                  lambda s, g: s.com_speed < p.fail_com_speed_m_s)
    return pre, perf_controlled


class KneelFromBack(PhaseMachine, Controller):
    """``kneel-from-back`` [LyingOnBackToKneel]: from lying on the back at rest to kneeling, by a backward roll.

    Description
        A closed-loop FSM on the pelvis rotation (the unwrapped pelvis pitch, sensed: 90 deg lying on the back,
        180 inverted, 270 prone) and contacts; time is only a safeguard. "swing": the legs swing up over the
        chest (hips to 125 deg at ``swing_rate_rad_s``), the trunk curls, the arms reach up beside the head: the
        body rocks up and rolls back onto the shoulders. "roll" (rotation past ``roll_at_deg``): the hips open
        (the legs go up into a brief headstand), the hands are planted beside the head and, while they touch,
        push the floor with ``roll_push_f*_n`` (shoulder and elbow torques by the arm Jacobian transpose,
        clamped by the strength table) so the head is unloaded and the hips pass over it. "land" (past
        ``land_at_deg``): the knees fold so the shins come down beyond the head; the arms keep pushing
        (``land_push_fz_n``). "settle" (rotation past ``landed_min_deg``, orientation prone, COM slower than
        ``landed_com_speed_m_s``): soft gains toward ``kneel``'s push-up pose (``settle_deg``) let the body come down
        on the belly until the prone ``kneel``'s pre-condition holds (lying or propped prone, slow). "rise": an
        internal prone ``kneel`` takes over from its start (hands placed, arms lift the chest while hips and
        knees fold, rise on the knees, hands off) to the balanced kneel. The roll numbers come from a random
        search over perturbed supine starts (now the tuning spec ``kneel-from-back``).

    Pre-conditions
        ``C_e``: lying on the back (orientation supine, ``Sensors.lying``, pelvis below
        ``supine_pelvis_max_m``), nothing within 1.5 m; ``R(q)``: at rest.

    Post-conditions
        Those of the prone ``kneel``: ``C_e`` both knees on the ground, hands, head and torso off it;
        ``R(q)`` trunk within 20 deg of vertical; ``C_b`` |COM velocity| < 0.05 m/s (``kneel-to-stand``'s
        pre-condition holds there).

    Expected performance (failure test)
        Fails when a phase of the roll outlasts its safeguard (``swing_max_s``, ``roll_max_s``,
        ``land_max_s``, ``settle_max_s``, then ``kneel``'s own budget for the rise), when the COM moves
        faster than ``fail_com_speed_m_s`` (thrown), when the rotation falls ``rolled_back_deg`` back from its peak
        before landing (rolled back onto the back), and in the rise by ``kneel``'s tests (on the knees:
        knees leave the ground, head or torso down, trunk beyond 75 deg). ``sampling_bounds``
        (``sampling_*``) give sampled starts of both outcomes.

    Parameters
        ``KneelFromBackParams``: poses ``swing_deg``, ``roll_deg``, ``land_deg``, ``settle_deg``; gains
        ``stiff_gains``, ``settle_gains``; rates ``*_rate_rad_s``; triggers ``roll_at_deg``, ``land_at_deg``,
        ``landed_*``; hand pushes ``*_push_f*_n``; safeguards ``*_max_s``,
        ``rolled_back_deg``, ``fail_com_speed_m_s``; sampling bounds ``sampling_*`` (about 60 % successes
        over 30 sampled starts); the rise uses ``kneel``'s parameters.

    Source
        Paper Table 1 (LyingOnBackToKneel), Fig. 4, section 6.1.
    """

    name = "kneel-from-back"
    weight = 12
    characters = ("terminator2d",)
    time_budget_s = (KneelFromBackParams.swing_max_s + KneelFromBackParams.roll_max_s
                     + KneelFromBackParams.land_max_s + KneelFromBackParams.settle_max_s + Kneel.time_budget_s)
    eval_horizon_s = 10.0
    params_cls = KneelFromBackParams

    # class-level conditions are those of the default params; an instance rebuilds them from its own
    pre, perf_controlled = conditions(KneelFromBackParams())
    post = Kneel.post
    sampling_bounds = PerturbationBounds(KneelFromBackParams.sampling_force_max_n,
                                         KneelFromBackParams.sampling_duration_s,
                                         KneelFromBackParams.sampling_target_offset_rad)

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        from stuntman.sim.world import CharacterConfig

        return StartSpec(CharacterConfig(kind=kind, name="c0", pose=dict(cls.default_params().supine_lying_deg),
                                         placement="ground", pitch_deg=-90.0), goal=Goal("kneel-from-back"))

    @classmethod
    def start_variants(cls, kind: str) -> dict[str, StartSpec]:
        """``relaxed``: on the back in ``default``'s relaxed posture (the state a retry starts from)."""
        from stuntman.sim.world import CharacterConfig

        return {"relaxed": StartSpec(CharacterConfig(kind=kind, name="c0", pose="relaxed", placement="ground",
                                                     pitch_deg=-90.0), goal=Goal("kneel-from-back"))}

    def __init__(self, info, params=None):
        super().__init__(info, params)
        p = self.params
        if p != KneelFromBackParams():  # the class level already holds the defaults'
            pre, self.perf_controlled = conditions(p)
            self.adopt_conditions(KneelFromBack, (pre, KneelFromBack.post, KneelFromBack.perf))
        self.kin = Planar2D(info)
        self.kp, self.kv = gain_vectors(info, p.stiff_gains)
        self.q_swing = info.pose_vector(p.swing_deg)
        self.q_roll = info.pose_vector(p.roll_deg)
        self.q_land = info.pose_vector(p.land_deg)
        self.kp_soft, self.kv_soft = gain_vectors(info, p.settle_gains)
        self.q_settle = info.pose_vector(p.settle_deg)
        self.kneel = Kneel(info)  # the prone get-up, reused for the last stage
        phase_ok = C.Condition("roll_phase_within_safeguard", "R(q)", lambda s, g: self._phase_in_time(s))
        not_back = C.Condition(f"not_rolled_back(<{p.rolled_back_deg:g}deg)", "R(q)",
                               lambda s, g: not self._rolled_back())
        in_rise = C.Condition("rising(phase=rise)", "R(q)", lambda s, g: self.phase == "rise")
        kneel_ok = C.Condition("kneel_performance", "R(q)",
                               lambda s, g: self.kneel.expected_performance(s, s.t - self.t_rise))
        self.perf_roll = phase_ok & not_back
        self.perf = self.perf_controlled & ((~in_rise & self.perf_roll) | (in_rise & kneel_ok))
        self._reset()

    def _reset(self) -> None:
        self.phase = "swing"
        self.t_phase = None
        self.t_rise = 0.0
        self.target = None
        self.rot = None  # unwrapped pelvis rotation backward from upright (rad)
        self.rot_peak = 0.0
        self.prev_pitch = None

    def on_activate(self, s) -> None:
        self._reset()
        self.t_phase = s.t
        self._track(s)

    def expected_performance(self, s, t: float) -> bool:
        # the phases carry their own safeguards; the rise is bounded by kneel's budget
        return self.perf.holds(s, None)

    def why_failed(self, s, t: float) -> str:
        failed = self.perf_controlled.failed(s, None)
        if self.phase == "rise":
            if not failed:
                return "in the rise (kneel): " + self.kneel.why_failed(s, s.t - self.t_rise)
        else:
            failed += self.perf_roll.failed(s, None)
        return (f"expected performance failed in phase {self.phase}: "
                + (", ".join(failed) if failed else "unspecified"))

    def _phase_in_time(self, s) -> bool:
        p = self.params
        limit = {"swing": p.swing_max_s, "roll": p.roll_max_s, "land": p.land_max_s,
                 "settle": p.settle_max_s}.get(self.phase, math.inf)
        return self.t_phase is None or s.t - self.t_phase <= limit

    def _rolled_back(self) -> bool:
        return self.rot is not None and self.rot < self.rot_peak - math.radians(self.params.rolled_back_deg)

    def _track(self, s) -> None:
        """Unwraps the pelvis pitch into a rotation that grows as the body rolls backward."""
        p = float(s.root_pitch)
        if self.prev_pitch is None:
            self.rot = -math.remainder(p, 2 * math.pi)  # (the root hinge angle may carry earlier turns)
        else:
            self.rot -= (p - self.prev_pitch + math.pi) % (2 * math.pi) - math.pi
        self.prev_pitch = p
        self.rot_peak = max(self.rot_peak, self.rot)

    def _start_rise(self, s) -> None:
        """Hands the settled prone body to the internal ``kneel``, from its start (hands phase)."""
        k = self.kneel
        k.on_activate(s)
        self.t_rise = s.t
        self._go("rise", s)

    def step(self, s) -> Command:
        prm = self.params
        if self.t_phase is None:
            self.on_activate(s)
        self._track(s)
        if self.target is None:
            self.target = np.array(s.q, dtype=float)
        deg = math.degrees(self.rot)
        if self.phase == "swing" and deg > prm.roll_at_deg:
            self._go("roll", s)
        if self.phase == "roll" and deg > prm.land_at_deg:
            self._go("land", s)
        if (self.phase == "land" and deg > prm.landed_min_deg and s.orientation == "prone"
                and s.com_speed < prm.landed_com_speed_m_s):
            self._go("settle", s)
        if self.phase == "settle":
            if self.kneel.preconditions(s) > 0:
                self._start_rise(s)
            else:
                return Command("pd", self.q_settle, self.kp_soft, self.kv_soft)
        if self.phase == "rise":
            return self.kneel.step(s)
        goal, rate = {"swing": (self.q_swing, prm.swing_rate_rad_s), "roll": (self.q_roll, prm.roll_rate_rad_s),
                      "land": (self.q_land, prm.roll_rate_rad_s)}[self.phase]
        stp = rate * CONTROL_DT_S
        self.target += np.clip(goal - self.target, -stp, stp)
        T = self.target.copy()
        if self.phase in ("roll", "land") and (body_touches(s, "forearm_l") or body_touches(s, "forearm_r")):
            fx, fz = (prm.roll_push_fx_n, prm.roll_push_fz_n) if self.phase == "roll" else (0.0, prm.land_push_fz_n)
            for i, tau in self.kin.arm_torques(s, fx, fz):
                T[i] = torque_target(s.q[i], s.qd[i], tau, self.kp[i], self.kv[i])
        return Command("pd", T, self.kp, self.kv)
