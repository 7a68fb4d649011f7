"""Tests for stuntman.characters (models built from the segment and joint tables) and their worlds.

Expectations are computed by hand from the data tables (de Leva 1996 segments, the joint/strength
table) and from the paper's joint counts (Faloutsos et al. 2001, Fig. 5), never from golden runs.
"""

from __future__ import annotations

import collections

import mujoco
import numpy as np
import pytest

import stuntman.controllers
from stuntman.characters import anthropometry as anth
from stuntman.characters import build_character
from stuntman.characters import joints as jt
from stuntman.control.actuation import ActuatorBank
from stuntman.sim.sensors import SensorSuite
from stuntman.sim.world import CharacterConfig, PropConfig, World

KINDS = ("skeleton3d", "terminator2d")
MASS_REL_TOL = 0.01  # each body's mass within 1 % of the table
MAX_FOOT_PENETRATION_M = 0.005
CONTROL_STEPS = 5  # physics steps per control tick (0.01 s at the 2 ms time step)
NOISE_SEEDS = range(5)

# Paper Fig. 5: hinge DOF per joint group of the 3D skeleton (sided groups: per side).
FIG5_AXIAL = {"head": 1, "neck": 3, "waist": 3}
FIG5_SIDED = {"shoulder": 2, "elbow": 2, "wrist": 2, "hip": 3, "knee": 1, "ankle": 2}


def _compiled(kind: str, **kw):
    spec, info = build_character(kind, **kw)
    return spec.compile(), info


def _name(m, obj, i):
    return mujoco.mj_id2name(m, obj, i)


def _standing_world(kind: str, **cfg) -> World:
    w = World([CharacterConfig(kind, **cfg)])
    w.reset()
    return w


# --- degrees of freedom ---------------------------------------------------------------------------
def test_skeleton3d_dimensions_match_paper_fig5():
    m, info = _compiled("skeleton3d")
    assert (m.nq, m.nv, m.nu) == (38, 37, 31)
    # one free root (7 qpos, 6 dof) + 31 one-dof hinges
    types = collections.Counter(int(t) for t in m.jnt_type)
    assert types == {int(mujoco.mjtJoint.mjJNT_FREE): 1, int(mujoco.mjtJoint.mjJNT_HINGE): 31}
    assert m.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    assert _name(m, mujoco.mjtObj.mjOBJ_JOINT, 0) == "root"
    assert 6 + len(info.hinges) == m.nv == 37

    groups = collections.Counter()
    for j in range(m.njnt):
        if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
            continue
        name = _name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        side = name[-1] if name[-2:] in ("_l", "_r") else None
        groups[(name.split("_")[0], side)] += 1
    expected = {(g, None): n for g, n in FIG5_AXIAL.items()}
    for g, n in FIG5_SIDED.items():
        expected[(g, "l")] = expected[(g, "r")] = n
    assert dict(groups) == expected
    assert sum(expected.values()) == 31


def test_terminator2d_dimensions_and_planar_root():
    m, info = _compiled("terminator2d")
    assert (m.nq, m.nv, m.nu) == (16, 16, 13)
    assert info.root_joints == ("root_x", "root_z", "root_pitch")
    jid = {n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in info.root_joints}
    assert m.jnt_type[jid["root_x"]] == mujoco.mjtJoint.mjJNT_SLIDE
    assert m.jnt_type[jid["root_z"]] == mujoco.mjtJoint.mjJNT_SLIDE
    assert m.jnt_type[jid["root_pitch"]] == mujoco.mjtJoint.mjJNT_HINGE
    np.testing.assert_allclose(m.jnt_axis[jid["root_x"]], [1, 0, 0])
    np.testing.assert_allclose(m.jnt_axis[jid["root_z"]], [0, 0, 1])
    np.testing.assert_allclose(m.jnt_axis[jid["root_pitch"]], [0, 1, 0])
    # all three root joints are on the pelvis
    pelvis = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "pelvis")
    assert all(m.jnt_bodyid[j] == pelvis for j in jid.values())
    # 13 sagittal hinges: every planar row of the table except the (merged) hand
    expected = [name for _, name, _, _ in jt.expand(planar=True)]
    assert list(info.hinges) == expected and len(expected) == 13
    # every non-root hinge turns about the medio-lateral (y) axis: the character stays in its plane
    for n in info.hinges:
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)
        assert abs(abs(m.jnt_axis[j][1]) - 1.0) < 1e-12, n


@pytest.mark.parametrize("kind", KINDS)
def test_actuators_drive_only_non_root_hinges_in_order(kind):
    m, info = _compiled(kind)
    root_ids = {mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in info.root_joints}
    assert m.nu == len(info.hinges)
    for a in range(m.nu):
        assert m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
        j = int(m.actuator_trnid[a, 0])
        assert j not in root_ids
        assert m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
        assert _name(m, mujoco.mjtObj.mjOBJ_JOINT, j) == info.hinges[a]  # actuator i drives hinge i
    driven = {int(m.actuator_trnid[a, 0]) for a in range(m.nu)}
    assert len(driven) == m.nu  # one actuator per hinge


# --- mass distribution (de Leva) ------------------------------------------------------------------
@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("mass", [73.0, 80.0, 55.5])
def test_total_mass_equals_parameter(kind, mass):
    m, info = _compiled(kind, mass_kg=mass)
    assert float(np.sum(m.body_mass)) == pytest.approx(mass, abs=1e-6)
    pelvis = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "pelvis")
    assert float(m.body_subtreemass[pelvis]) == pytest.approx(mass, abs=1e-6)
    assert anth.total_mass_fraction() == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("mass", [73.0, 80.0])
def test_body_masses_follow_de_leva_table(kind, mass):
    m, info = _compiled(kind, mass_kg=mass)
    S = anth.SEGMENTS

    def body_mass(name):
        return float(m.body_mass[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)])

    for name, kg in info.body_mass_expected.items():
        assert body_mass(name) == pytest.approx(kg, rel=MASS_REL_TOL), name
    # directly from the table, by hand
    by_hand = {
        "pelvis": S["lower_trunk"].mass_frac * mass,
        "torso": (S["mid_trunk"].mass_frac + S["upper_trunk"].mass_frac) * mass,
        "head": S["head"].mass_frac * mass,
    }
    for side in ("l", "r"):
        by_hand[f"thigh_{side}"] = S["thigh"].mass_frac * mass
        by_hand[f"shank_{side}"] = S["shank"].mass_frac * mass
        by_hand[f"foot_{side}"] = S["foot"].mass_frac * mass
        by_hand[f"upper_arm_{side}"] = S["upper_arm"].mass_frac * mass
        if kind == "terminator2d":  # hand merged into the forearm
            by_hand[f"forearm_{side}"] = (S["forearm"].mass_frac + S["hand"].mass_frac) * mass
        else:
            by_hand[f"forearm_{side}"] = S["forearm"].mass_frac * mass
            by_hand[f"hand_{side}"] = S["hand"].mass_frac * mass
    # e.g. the 73 kg thigh: 0.1416 * 73 = 10.337 kg
    if mass == 73.0:
        assert by_hand["thigh_l"] == pytest.approx(10.3368, abs=1e-4)
    bodies = {_name(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(1, m.nbody)}
    assert bodies == set(by_hand)  # every body is accounted for
    for name, kg in by_hand.items():
        assert body_mass(name) == pytest.approx(kg, rel=MASS_REL_TOL), name
    assert sum(by_hand.values()) == pytest.approx(mass, abs=1e-9)


@pytest.mark.parametrize("kind", KINDS)
def test_inertias_positive_and_satisfy_triangle_inequality(kind):
    m, _ = _compiled(kind)
    for b in range(1, m.nbody):
        i1, i2, i3 = sorted(m.body_inertia[b])
        assert i1 > 0, _name(m, mujoco.mjtObj.mjOBJ_BODY, b)
        assert i1 + i2 >= i3 * (1 - 1e-9), _name(m, mujoco.mjtObj.mjOBJ_BODY, b)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("height", [1.5, 2.0])
def test_height_scales_standing_pelvis_height_and_stature(kind, height):
    ref = _standing_world(kind)
    w = _standing_world(kind, height_m=height)
    z_ref = ref.data.xpos[ref.characters[0].root_body, 2]
    z = w.data.xpos[w.characters[0].root_body, 2]
    ratio = height / anth.REFERENCE_HEIGHT_M
    # proportional up to the fixed 0.5 mm initial foot penetration
    assert z == pytest.approx(z_ref * ratio, abs=1e-3)
    assert w.characters[0].info.standing_pelvis_height_m == pytest.approx(
        ref.characters[0].info.standing_pelvis_height_m * ratio, rel=1e-12)
    # the vertex (top of the head sphere) is at the stature, slightly less for the 5 deg knee bend
    m, d = w.model, w.data
    hg = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "c0/head_geom")
    vertex = d.geom_xpos[hg, 2] + m.geom_size[hg, 0]
    assert vertex == pytest.approx(height, rel=0.01)
    assert vertex <= height


def test_out_of_range_parameters_and_unknown_kind_raise():
    with pytest.raises(ValueError, match="skeleton3d"):
        build_character("robot")
    with pytest.raises(ValueError):
        build_character("skeleton3d", height_m=3.0)
    with pytest.raises(ValueError):
        build_character("skeleton3d", mass_kg=10.0)


# --- strength and range of motion ------------------------------------------------------------------
def _table_rows(kind):
    planar = kind == "terminator2d"
    return [(row, name) for row, name, _, _ in jt.expand(planar) if not (planar and row.body == "hand")]


@pytest.mark.parametrize("kind", KINDS)
def test_actuator_forcerange_equals_strength_table(kind):
    m, info = _compiled(kind)
    rows = _table_rows(kind)
    assert [n for _, n in rows] == list(info.hinges)
    for a, (row, name) in enumerate(rows):
        assert _name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) == name
        assert m.actuator_forcelimited[a] == 1, name
        lo, hi = row.torque_nm
        np.testing.assert_array_equal(m.actuator_forcerange[a], [-lo, hi], err_msg=name)
        assert info.torque_lo[a] == lo and info.torque_hi[a] == hi


@pytest.mark.parametrize("kind", KINDS)
def test_hinge_ranges_are_radians_from_table(kind):
    m, info = _compiled(kind)
    for row, name in _table_rows(kind):
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        assert m.jnt_limited[j] == 1, name
        expected = np.array(row.range_deg) * np.pi / 180.0
        np.testing.assert_allclose(m.jnt_range[j], expected, rtol=0, atol=1e-12, err_msg=name)
        # a degree/radian mix-up would give ranges far beyond a full turn
        assert np.all(np.abs(m.jnt_range[j]) <= np.pi + 1e-12), name
    np.testing.assert_allclose(info.range_rad,
                               [np.deg2rad(r.range_deg) for r, _ in _table_rows(kind)], atol=1e-12)
    # the elbow extends to 0 and flexes to 145 deg (2.531 rad)
    j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "elbow_flexion_l")
    np.testing.assert_allclose(m.jnt_range[j], [0.0, 2.5307274153917776], atol=1e-12)


def test_right_side_axes_are_mirrored():
    m, _ = _compiled("skeleton3d")
    for row in jt.HINGES:
        if not row.sided:
            continue
        jl = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{row.name}_l")
        jr = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{row.name}_r")
        ax, ay, az = row.axis
        np.testing.assert_allclose(m.jnt_axis[jl], row.axis, atol=1e-12, err_msg=row.name)
        np.testing.assert_allclose(m.jnt_axis[jr], [-ax, ay, -az], atol=1e-12, err_msg=row.name)


# --- scenes: compile and step without warnings ----------------------------------------------------
SCENES = {
    "skeleton3d": ([CharacterConfig("skeleton3d")], []),
    "terminator2d": ([CharacterConfig("terminator2d")], []),
    "two_characters_all_props": (
        [CharacterConfig("skeleton3d", name="c0", x=-1.5, y=1.5),
         CharacterConfig("terminator2d", name="c1", x=-1.5)],
        [PropConfig("chair"), PropConfig("stairs", x=5), PropConfig("ball", x=3, y=2)],
    ),
}


@pytest.mark.parametrize("scene", sorted(SCENES))
def test_scene_steps_one_second_without_warnings(scene):
    chars, props = SCENES[scene]
    w = World(chars, props)
    w.reset()
    m, d = w.model, w.data
    assert len(w.characters) == len(chars)
    d.ctrl[:] = 0.0  # position servos pull every hinge to 0 (straight): fine for a warning check
    n = int(round(1.0 / m.opt.timestep))
    mujoco.mj_step(m, d, n)
    assert d.time == pytest.approx(1.0)
    assert [int(d.warning[i].number) for i in range(len(d.warning))] == [0] * len(d.warning)
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
    for ch in w.characters:  # nobody fell through the floor
        assert d.xpos[ch.root_body, 2] > 0.3


# --- foot contact geometry --------------------------------------------------------------------------
def _contact_pairs(w: World):
    m, d = w.model, w.data
    return [tuple(_name(m, mujoco.mjtObj.mjOBJ_GEOM, int(g)) for g in d.contact[i].geom) for i in range(d.ncon)]


def _foot_names(w: World):
    ch = w.characters[0]
    return {ch.prefix + g for gs in ch.info.foot_geoms.values() for g in gs}


def _foot_floor_and_other_contacts(w: World):
    feet = _foot_names(w)
    touching, other = set(), []
    for a, b in _contact_pairs(w):
        if "floor" in (a, b) and ({a, b} - {"floor"}) <= feet:
            touching |= {a, b} - {"floor"}
        else:
            other.append((a, b))
    return touching, other


@pytest.mark.parametrize("kind", KINDS)
def test_stand_pose_all_eight_foot_spheres_touch_and_nothing_else(kind):
    w = _standing_world(kind)
    feet = _foot_names(w)
    assert len(feet) == 8
    touching, other = _foot_floor_and_other_contacts(w)
    assert touching == feet
    assert other == []
    assert w.data.ncon == 8
    # each sphere is the designed 0.5 mm into the floor
    np.testing.assert_allclose([w.data.contact[i].dist for i in range(8)], -0.0005, atol=1e-9)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("seed", NOISE_SEEDS)
def test_noisy_stand_all_foot_spheres_touch(kind, seed):
    w = World([CharacterConfig(kind, joint_noise_rad=0.02)])
    w.reset(rng=np.random.default_rng(seed))
    touching, _ = _foot_floor_and_other_contacts(w)
    assert touching == _foot_names(w)
    # the noise did change the pose (otherwise the test would prove nothing)
    ch = w.characters[0]
    q = w.data.qpos[ch.hinge_qadr]
    assert np.max(np.abs(q - ch.info.pose_vector("stand"))) > 1e-3


@pytest.mark.parametrize("kind", [
    "skeleton3d",
    "terminator2d",
])
def test_noisy_stand_has_no_contact_besides_the_feet(kind):
    bad = {}
    for seed in NOISE_SEEDS:
        w = World([CharacterConfig(kind, joint_noise_rad=0.02)])
        w.reset(rng=np.random.default_rng(seed))
        _, other = _foot_floor_and_other_contacts(w)
        if other:
            bad[seed] = other
    assert bad == {}


# --- penetration while balancing ---------------------------------------------------------------------
@pytest.mark.parametrize("kind", KINDS)
def test_balance_keeps_foot_penetration_small(kind):
    w = _standing_world(kind)
    m, d = w.model, w.data
    ch = w.characters[0]
    suite = SensorSuite(w)
    ctrl = stuntman.controllers.make("balance", ch.info)
    bank = ActuatorBank(m, d, ch)
    feet = set(np.concatenate(list(ch.foot_geoms.values())).tolist())
    max_pen = 0.0
    while d.time < 2.0 - 1e-9:
        s = suite.update()[0]
        bank.apply(ctrl.step(s))
        mujoco.mj_step(m, d, CONTROL_STEPS)
        for i in range(d.ncon):
            c = d.contact[i]
            assert feet & {int(c.geom[0]), int(c.geom[1])}, "only the feet may touch"
            max_pen = max(max_pen, -float(c.dist))
    assert max_pen < MAX_FOOT_PENETRATION_M
    s = suite.update()[0]
    assert s.standing and s.feet_on_ground


@pytest.mark.parametrize("kind", KINDS)
def test_contact_forces_act_only_at_touch(kind):
    """Physical honesty: a contact that carries normal force has (numerically) touching surfaces."""
    w = _standing_world(kind)
    m, d = w.model, w.data
    ch = w.characters[0]
    suite = SensorSuite(w)
    ctrl = stuntman.controllers.make("balance", ch.info)
    bank = ActuatorBank(m, d, ch)
    f6 = np.zeros(6)
    worst_gap, loaded = -np.inf, 0.0
    while d.time < 1.0 - 1e-9:
        bank.apply(ctrl.step(suite.update()[0]))
        mujoco.mj_step(m, d, CONTROL_STEPS)
        for i in range(d.ncon):
            mujoco.mj_contactForce(m, d, i, f6)
            if f6[0] > 1e-6:  # normal force in the contact frame
                loaded += f6[0]
                worst_gap = max(worst_gap, float(d.contact[i].dist))
    assert loaded > 0.0  # the floor carries the body
    assert worst_gap <= 0.0005  # no force across a gap wider than 0.5 mm
    # and the soles rest on the floor: lowest foot-sphere point within 0.5 mm of z = 0
    geoms = np.concatenate(list(ch.foot_geoms.values()))
    bottoms = d.geom_xpos[geoms, 2] - m.geom_size[geoms, 0]
    assert np.all(bottoms < 0.0005)
