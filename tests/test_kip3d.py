"""The 3D kip-up (``stuntman.controllers.stunts.kip``).

What is measured (see the controller's docstring): from the nominal start (supine at rest, small perturbations)
the roll back, the kick into flight and the landing on the feet work for most seeds; with the in-flight tuck and
capture-point foot placement the body lands in a crouch over the feet and rises to standing in part of the
trials. These tests check what holds: the ballistic part (pelvis high after the kick, feet land with pelvis and
torso off the floor), standing (balance's pre-conditions) from the nominal start for at least
``MIN_STANDING`` of ``NOMINAL_SEEDS``, honest failure reporting (never a false success; a push during the kick
is detected), that a standing start is refused, and the ``kip`` scenario's sequence."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import stuntman
from stuntman.control.controller import Goal
from stuntman.control.params import FrozenMap
from stuntman.controllers.stunts.kip import Kip, KipParams
from stuntman.learn.episode import PerturbationBounds, PerturbedStart
from stuntman.scenarios.base import Scenario
from stuntman.scenarios.kip import kip
from stuntman.sim.loads import TOLERANCES
from stuntman.sim.sensors import SensorSuite
from stuntman.sim.world import CharacterConfig, World

KIND = "skeleton3d"
NOMINAL_SEEDS = (0, 1, 2, 3)
MIN_CLEAN_LANDINGS = 3  # of 4 (measured 4/4 with the committed tables)
FLIGHT_PELVIS_M = 0.8  # the pelvis rises at least this high after the kick (measured ~1.0 m)
PELVIS_MAX_BW = 4.0  # kip scenario seed 0: the pelvis's peak contact load (measured 2.3 BW; 5.8 with stiff "ready")
MIN_STANDING = 3  # of NOMINAL_SEEDS stand up (balance's pre-conditions and Sensors.standing); measured 4/4


def _run_kip(seed):
    ps = PerturbedStart("kip", KIND, np.random.default_rng(seed), PerturbationBounds())
    s = ps.s
    ctrl = Kip(ps.ch.info)
    ctrl.goal = Goal("kip")
    pre = ctrl.preconditions(s, ctrl.goal) > 0
    ctrl.on_activate(s)
    t0, label = s.t, 0
    while label == 0:
        el = s.t - t0
        if not ctrl.expected_performance(s, el):
            label = -1
        elif ctrl.postconditions(s):
            label = 1
        elif el > ctrl.eval_horizon_s:
            label = -1
        else:
            ps._tick(ctrl)
            s = ps.suite.update()[0]
    return pre, label, ctrl, s, bool(ps.audit.report()["clean"])


def test_kip_kicks_into_flight_and_lands_on_the_feet():
    runs = [_run_kip(sd) for sd in NOMINAL_SEEDS]
    assert all(pre for pre, *_ in runs)
    assert all(clean for *_, clean in runs)
    landed = sum(c.landed_clean and c.max_pelvis > FLIGHT_PELVIS_M for _, _, c, _, _ in runs)
    assert landed >= MIN_CLEAN_LANDINGS, [(c.max_pelvis, c.landed_clean) for _, _, c, _, _ in runs]
    for _, label, c, s, _ in runs:  # never a false success: a success is standing
        if label == 1:
            assert s.standing


def test_kip_stands_up_from_the_nominal_start():
    runs = [_run_kip(sd) for sd in NOMINAL_SEEDS]
    stood = 0
    for pre, label, c, s, clean in runs:
        assert pre and clean
        if label == 1:  # a success is a standing, settled body on its feet only
            assert s.standing and s.feet_on_ground and not s.non_foot_contact
            assert s.pelvis_height > 0.85 * c.info.standing_pelvis_height_m
            assert c.landed_clean and c.phase == "settle"
            stood += 1
    assert stood >= MIN_STANDING, [(lab, c.phase) for _, lab, c, _, _ in runs]


def test_kip_refuses_a_standing_start():
    world = World([CharacterConfig(KIND, "c0")])
    world.reset(np.random.default_rng(0))
    s = SensorSuite(world).update()[0]
    ctrl = Kip(world.characters[0].info)
    assert ctrl.preconditions(s, Goal("kip")) == 0
    assert ctrl.explain_pre(s, Goal("kip"))["C_e:supine_lying"] is False


def _supine(script, duration=4.0, pool=("kip", "default")):
    cfg = CharacterConfig(KIND, "c0", pose=dict(KipParams().lying_deg), placement="ground", pitch_deg=-90.0)
    return Scenario(name="probe-kip", description="probe", characters=[cfg], duration_s=duration,
                    pools={"c0": list(pool)}, script=list(script), command_jitter_s=0.0)


def test_kip_reports_failure_when_pushed_during_the_kick():
    r = stuntman.run(_supine(["0.3 kip", "1.0 push 600 back 0.8"]), seed=0, write=False)
    kinds = [(e["event"], e["controller"]) for e in r.events]
    assert ("failure", "kip") in kinds, kinds
    assert ("success", "kip") not in kinds
    assert r.summary["characters"]["c0"]["audit"]["clean"]


def test_kip_scenario_sequence():
    """Seed 0 (measured: 10 of seeds 0-9 end standing in balance): default -> kip -> balance, standing at the end;
    and the loads of the roll back: the neck within its tolerance (the kick starts earlier in the roll back, the
    chin tucked by the neck's own servos; measured 217-239 N m at the neck-flexion stop over seeds 0-9, seed 0
    218; before the params file 707-860, seed 0 715) and the pelvis not slammed into the floor by "ready"
    (soft ``ready_gains``; seed 0 2.3 BW, before 5.8)."""
    r = stuntman.run(kip(), seed=0, write=False)
    seq = r.sequence()
    assert seq == ["default", "kip", "balance"], seq
    kinds = [(e["event"], e["controller"]) for e in r.events]
    assert ("success", "kip") in kinds and ("failure", "kip") not in kinds, kinds
    ch = r.summary["characters"]["c0"]
    assert ch["audit"]["clean"]
    assert ch["final"]["standing"]
    loads = ch["audit"]["loads"]
    assert loads["joint_stop_peak_nm"]["neck_flexion"] <= TOLERANCES["neck_flexion_moment"].limit, loads["joint_stop_peak_nm"]
    assert not [e for e in loads["exceedances"] if e["load"].startswith("neck")], loads["exceedances"]
    assert loads["contact_peak_bw"]["pelvis"] < PELVIS_MAX_BW, loads["contact_peak_bw"]


GUARD_SEEDS = (5, 9)  # kip scenario seeds that sat back onto the seat in the crouch before the crouch guard


def test_kip_scenario_stands_where_the_crouch_used_to_sit_back():
    for sd in GUARD_SEEDS:
        r = stuntman.run(kip(), seed=sd, write=False)
        assert r.sequence() == ["default", "kip", "balance"], (sd, r.sequence())
        assert r.summary["characters"]["c0"]["audit"]["clean"]
        assert r.summary["characters"]["c0"]["final"]["standing"]


def _crouch_sensors(com_behind_m):
    """A body folded forward (pitch 150 deg, past the squat's reference) with the COM behind the ankles."""
    phi = np.radians(150.0)
    return SimpleNamespace(trunk_up=np.array([-np.cos(phi), 0.0, np.sin(phi)]), ankle_mid=np.zeros(3),
                           com=np.array([-com_behind_m, 0.0, 0.5]), com_vel=np.zeros(3))


def test_crouch_guard_never_extends_the_trunk_with_the_com_behind():
    world = World([CharacterConfig(KIND, "c0")])
    ctrl = Kip(world.characters[0].info)
    ctrl.fwd = (1.0, 0.0)
    i_hip = ctrl.i_hip[0]

    def hip_target(com_behind_m, ctrl=ctrl):
        t = ctrl.q_squat.copy()
        ctrl.phi_prev = 150.0
        ctrl._trunk_control(_crouch_sensors(com_behind_m), t, 0.0)
        return t[i_hip]

    p = ctrl.params
    far = p.ref_ahead_m + p.guard_start_m + 0.05  # m behind the ankles: the guard acts
    assert hip_target(far) >= ctrl.q_squat[i_hip] - 1e-9  # the trunk feedback only flexes
    assert hip_target(-0.1) < ctrl.q_squat[i_hip]  # COM ahead: folded past the reference -> extends
    unguarded = Kip(world.characters[0].info, params=p.replace(guard_no_extend=False))
    unguarded.fwd = (1.0, 0.0)
    assert hip_target(far, unguarded) < ctrl.q_squat[i_hip]  # without the guard it would extend


def _info(**body):
    return World([CharacterConfig(KIND, "c0", **body)]).characters[0].info


def test_kip_law_is_rescaled_to_the_body_and_is_the_tuned_law_on_the_reference_body():
    """``body_law``: the dimensional numbers (``KIP_BODY_DIMS``) follow ``control.body_scale``; on the reference
    body every factor is 1.0 and the params are the tuned ones, unchanged (the same object)."""
    from stuntman.control import body_scale
    from stuntman.controllers.stunts.kip import KIP_BODY_DIMS, body_law

    p = Kip.default_params()
    ref = _info()
    assert body_law(p, ref) is p
    assert Kip(ref).params == p
    tall = _info(height_m=1.92, mass_kg=85.0)
    f = body_scale.factors(tall)
    q = Kip(tall).params
    assert f["leg"] > 1.05
    for name, dim in KIP_BODY_DIMS.items():
        assert getattr(q, name) == pytest.approx(getattr(p, name) * f[dim]), name
    assert q.flight_dx_ref_m == pytest.approx(p.flight_dx_ref_m * f["leg"])  # a length scales with the leg
    assert q.prep_rate_rad_s < p.prep_rate_rad_s  # a longer pendulum rolls back more slowly
    assert body_law(p.replace(scale_to_body=False), tall).prep_rate_rad_s == p.prep_rate_rad_s


def test_kip_per_body_corrections_apply_per_unit_of_their_feature():
    """``body_adjusted``: each correction map adds its deltas per unit of its feature (female 1; long leg
    leg / leg_ref - 1; low friction ref - mu, applied at activation from the sensed floor); none on the
    reference body on the reference floor."""
    from stuntman.control import body_scale
    from stuntman.controllers.stunts.kip import adjust_features, body_adjusted

    p = KipParams().replace(female_adjust=FrozenMap({"tuck_phi_deg": 5.0, "kick_deg.hip_flexion": -4.0}),
                            long_leg_adjust=FrozenMap({"tuck_phi_deg": 100.0}),
                            low_friction_adjust=FrozenMap({"ref_ahead_m": 0.1}))
    ref = _info()
    assert adjust_features(p, ref, 1.0) == (0.0, 0.0, 0.0, 0.0)
    assert body_adjusted(p, ref, 1.0) is p
    fem = _info(sex="female")
    q = body_adjusted(p, fem, 1.0)
    assert q.tuck_phi_deg == pytest.approx(p.tuck_phi_deg + 5.0)
    assert q.kick_deg["hip_flexion"] == pytest.approx(p.kick_deg["hip_flexion"] - 4.0)
    assert q.kick_deg["knee_flexion"] == p.kick_deg["knee_flexion"]
    tall = _info(height_m=1.92, mass_kg=85.0)
    leg = body_scale.leg_length_m(tall) / body_scale.REFERENCE_LEG_M - 1.0
    assert body_adjusted(p, tall, 1.0).tuck_phi_deg == pytest.approx(p.tuck_phi_deg + 100.0 * leg)
    assert body_adjusted(p, ref, 0.7).ref_ahead_m == pytest.approx(p.ref_ahead_m + 0.1 * 0.3)
    assert body_adjusted(p, ref, 1.2).ref_ahead_m == p.ref_ahead_m  # a grippier floor: no correction
    with pytest.raises(ValueError):
        body_adjusted(p.replace(female_adjust=FrozenMap({"long_leg_adjust": 1.0})), fem, 1.0)
    # the floor's correction reaches the controller at activation, from the sensed friction
    world = World([CharacterConfig(KIND, "c0")], floor_friction=0.7)
    world.reset(np.random.default_rng(0))
    s = SensorSuite(world).update()[0]
    ctrl = Kip(world.characters[0].info, params=p.replace(scale_to_body=False))
    assert ctrl.params.ref_ahead_m == p.ref_ahead_m
    ctrl.on_activate(s)
    assert ctrl.params.ref_ahead_m == pytest.approx(p.ref_ahead_m + 0.1 * 0.3)


FEMALE_BODY = {"height_m": 1.74, "mass_kg": 66.0, "sex": "female"}
MIN_FEMALE_STANDING = 2  # of NOMINAL_SEEDS (measured 3/4 with params/kip.json's female_adjust, 0/4 without)


def test_kip_stands_on_a_female_body():
    """The female strength table (``characters.body.SEX_STRENGTH_FACTOR``: 0.61-0.78 of the male's per unit of
    size) leaves the kick short: without ``female_adjust`` every female body of ``evaluate kip --vary`` sat back
    after the touchdown (0/28 at seed 0). With it (params/kip.json) the body stands, and a success is standing."""
    stood = 0
    for sd in NOMINAL_SEEDS:
        ps = PerturbedStart("kip", KIND, np.random.default_rng(sd), PerturbationBounds(), body=FEMALE_BODY)
        box = {}
        ep = ps.finish(lambda c, s: box.setdefault("c", c))
        assert ep.pre_held and ep.audit_clean
        if ep.label > 0:
            end = ps.suite.sensors[0]
            assert end.standing and end.feet_on_ground and not end.non_foot_contact
            assert box["c"].phase == "settle"
            stood += 1
    assert Kip.default_params().female_adjust, "the female correction is in params/kip.json"
    assert stood >= MIN_FEMALE_STANDING, stood
