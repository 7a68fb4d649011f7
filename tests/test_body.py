"""Body and floor parameters: floor friction that reaches the compiled contacts, height / mass / sex on
every path with their valid ranges, and strength and servo gains that follow the scaling law of
``characters.body`` (the reference body keeps the joint table exactly)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from stuntman.characters import anthropometry as anth
from stuntman.characters import body as body_law
from stuntman.characters import build_character
from stuntman.characters import joints as jt
from stuntman.control.controller import GainRow, gain_vectors
from stuntman.scenarios import overrides
from stuntman.scenarios import registry as scenario_registry
from stuntman.sim.world import CharacterConfig, PropConfig, World

STUNTMAN = [sys.executable, "-m", "stuntman.cli"]


def _cli(*args):
    env = dict(os.environ, MUJOCO_GL="egl")
    return subprocess.run(STUNTMAN + list(args), capture_output=True, text=True, env=env, timeout=300)


def _floor_contacts(w: World, n_steps: int = 50) -> np.ndarray:
    """Friction rows of the contacts between the floor (or stairs) and the character after n steps."""
    m, d = w.model, w.data
    w.reset()
    mujoco.mj_step(m, d, n_steps)
    floor = {g for g in range(m.ngeom) if m.geom_bodyid[g] == 0 or "stairs" in (m.geom(g).name or "")}
    rows = [d.contact.friction[i].copy() for i in range(d.ncon)
            if int(d.contact.geom1[i]) in floor or int(d.contact.geom2[i]) in floor]
    assert rows, "the standing body must touch the floor"
    return np.array(rows)


# --- floor friction --------------------------------------------------------------------------------
@pytest.mark.parametrize("mu", [0.3, 0.6, 1.0, 1.5])
def test_floor_friction_reaches_the_compiled_contacts(mu):
    w = World([CharacterConfig("skeleton3d")], floor_friction=mu)
    fr = _floor_contacts(w)
    np.testing.assert_array_equal(fr[:, 0], mu)  # sliding friction of every floor contact
    np.testing.assert_array_equal(fr[:, 1], mu)  # (both tangent directions of the pyramid)


def test_stairs_take_the_floor_friction_and_body_contacts_keep_theirs():
    w = World([CharacterConfig("skeleton3d", x=-0.6, z=0.85)], [PropConfig("stairs")], floor_friction=0.4)
    fr = _floor_contacts(w)
    np.testing.assert_array_equal(fr[:, 0], 0.4)
    m = w.model
    body_geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] != 0 and "stairs" not in (m.geom(g).name or "")]
    assert np.all(m.geom_friction[body_geoms, 0] == 1.0)


def test_friction_out_of_range_is_rejected():
    with pytest.raises(ValueError, match="0.1-2"):
        World([CharacterConfig("skeleton3d")], floor_friction=0.01)


def test_friction_scenario_parameter_and_summary():
    import stuntman

    r = stuntman.run("stand-3d", duration=0.1, write=False, params={"friction": "0.7"})
    assert r.summary["floor"] == {"friction": 0.7, "contact": "stiff"}  # the skeleton's default floor
    assert r.world.model.geom_friction[0, 0] == 0.7
    r = stuntman.run("stand-3d", duration=0.1, write=False, params={"floor_contact": "damped"})
    assert r.summary["floor"] == {"friction": 1.0, "contact": "damped"}  # opt-in
    r = stuntman.run("stand-2d", duration=0.1, write=False)
    assert r.summary["floor"] == {"friction": 1.0, "contact": "damped"}  # the terminator's default
    r = stuntman.run("stand-2d", duration=0.1, write=False, params={"floor_contact": "stiff"})
    assert r.summary["floor"] == {"friction": 1.0, "contact": "stiff"}  # the opt-out


# --- body parameters -------------------------------------------------------------------------------
def test_female_table_sums_to_body_mass_and_changes_proportions():
    assert abs(anth.total_mass_fraction("female") - 1.0) < 1e-12
    spec, info = build_character("skeleton3d", 1.65, 60.0, sex="female")
    m = spec.compile()
    assert m.body_subtreemass[1] == pytest.approx(60.0, rel=1e-9)
    _, male = build_character("skeleton3d", 1.65, 60.0)
    fem_thigh = info.body_mass_expected["thigh_l"]
    assert fem_thigh == pytest.approx(60.0 * 0.1478 / 0.9999)
    assert male.body_mass_expected["thigh_l"] == pytest.approx(60.0 * 0.1416)
    # de Leva's female thigh is relatively shorter: the standing hip is lower at the same height
    assert info.standing_pelvis_height_m < male.standing_pelvis_height_m


@pytest.mark.parametrize("h,m,sex,needle", [
    (1.40, 60.0, "male", "1.50-2.00 m"), (2.10, 90.0, "male", "1.50-2.00 m"),
    (1.80, 50.0, "male", "BMI 17-32"), (1.60, 90.0, "female", "BMI 17-32"), (1.74, 73.0, "robot", "male, female"),
])
def test_body_out_of_range_names_the_range(h, m, sex, needle):
    with pytest.raises(ValueError, match=needle.replace(".", r"\.")):
        body_law.check_body(h, m, sex)


def test_overrides_reach_every_character_and_the_summary():
    import stuntman

    over, rest = overrides.split({"height": "1.6", "mass": 55, "sex": "female", "friction": 0.9, "n": 2})
    assert rest == {"n": 2}
    sc = overrides.apply(scenario_registry.get("crowd", **rest), over)
    assert all((c.height_m, c.mass_kg, c.sex) == (1.6, 55.0, "female") for c in sc.characters)
    r = stuntman.run("stand-3d", duration=0.1, write=False, params={"height": 1.9, "mass": 90, "sex": "female"})
    b = r.summary["characters"]["c0"]["body"]
    assert (b["height_m"], b["mass_kg"], b["sex"]) == (1.9, 90.0, "female")
    assert r.world.characters[0].mass == pytest.approx(90.0)


@pytest.mark.parametrize("args,needle", [
    (["--height", "2.3"], "1.50-2.00 m"), (["--mass", "30"], "BMI 17-32"), (["--sex", "x"], "male, female"),
    (["--friction", "3"], "0.1-2"),
])
def test_cli_run_body_out_of_range_is_one_line_exit_2(args, needle, tmp_path):
    r = _cli("run", "stand-3d", "--out", str(tmp_path / "o"), *args)
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0 and r.stderr.startswith("error: ") and needle in r.stderr
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_cli_run_records_body_and_floor(tmp_path):
    out = tmp_path / "o"
    r = _cli("run", "stand-2d", "--out", str(out), "--duration", "0.2", "--height", "1.6", "--mass", "52",
             "--sex", "female", "--friction", "0.8")
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["floor"]["friction"] == 0.8
    assert s["characters"]["c0"]["body"]["sex"] == "female"
    assert s["characters"]["c0"]["body"]["height_m"] == 1.6


# --- strength scaling ------------------------------------------------------------------------------
def _table(planar=False):
    rows = [(r, n) for r, n, _, _ in jt.expand(planar) if not (planar and r.body == "hand")]
    return (np.array([r.torque_nm[0] for r, _ in rows]), np.array([r.torque_nm[1] for r, _ in rows]))


@pytest.mark.parametrize("kind", ["skeleton3d", "terminator2d"])
def test_reference_body_keeps_the_joint_table_exactly(kind):
    spec, info = build_character(kind)
    lo, hi = _table(info.planar)
    assert np.array_equal(info.torque_lo, lo) and np.array_equal(info.torque_hi, hi)
    m = spec.compile()
    assert np.array_equal(m.actuator_forcerange[:, 0], -lo) and np.array_equal(m.actuator_forcerange[:, 1], hi)
    tmax = np.maximum(lo, hi)
    assert np.array_equal(m.actuator_gainprm[:, 0], 4.0 * tmax)
    assert np.array_equal(m.actuator_biasprm[:, 2], -0.15 * tmax)
    kp, kv = gain_vectors(info, (GainRow("*", 3.0, 0.2),))
    assert np.array_equal(kp, 3.0 * tmax) and np.array_equal(kv, 0.2 * tmax)


@pytest.mark.parametrize("h,m", [(1.5, 45.0), (1.6, 80.0), (2.0, 100.0), (1.9, 62.0)])
def test_scaled_male_follows_the_mass_height_law(h, m):
    _, ref = build_character("skeleton3d")
    _, info = build_character("skeleton3d", h, m)
    s = (m * h) / (73.0 * 1.74)
    np.testing.assert_allclose(info.torque_hi, ref.torque_hi * s, rtol=1e-12)
    np.testing.assert_allclose(info.torque_lo, ref.torque_lo * s, rtol=1e-12)
    kp_r, kv_r = gain_vectors(ref, (GainRow("*", 3.0, 0.2),))
    kp, kv = gain_vectors(info, (GainRow("*", 3.0, 0.2),))
    np.testing.assert_allclose(kp, kp_r * s, rtol=1e-12)
    np.testing.assert_allclose(kv, kv_r * s * np.sqrt(h / 1.74), rtol=1e-12)


def test_servo_natural_frequency_scales_as_the_pendulum_frequency():
    """sqrt(kp / I) about each joint goes as sqrt(g / L), the damping ratio stays the same."""
    def knee(h, m):
        w = World([CharacterConfig("skeleton3d", height_m=h, mass_kg=m)])
        w.reset()
        mm, d = w.model, w.data
        ch = w.characters[0]
        j = ch.info.hinges.index("knee_flexion_l")
        M = np.zeros((mm.nv, mm.nv))
        mujoco.mj_fullM(mm, d, M)
        dof = ch.hinge_dadr[j]
        inertia = M[dof, dof]
        kp, kv = gain_vectors(ch.info, (GainRow("*", 3.0, 0.2),))
        return np.sqrt(kp[j] / inertia), kv[j] / (2 * np.sqrt(kp[j] * inertia))

    w0, z0 = knee(1.74, 73.0)
    for h, m in ((1.5, 50.0), (2.0, 95.0)):
        w1, z1 = knee(h, m)
        # the armature (fixed) makes the joint inertia not exactly m h^2: within 3 %
        assert w1 / w0 == pytest.approx(np.sqrt(1.74 / h), rel=0.03)
        assert z1 / z0 == pytest.approx(1.0, rel=0.03)


def test_female_strength_factor_by_joint_group():
    _, male = build_character("skeleton3d", 1.65, 60.0)
    _, fem = build_character("skeleton3d", 1.65, 60.0, sex="female")
    ratio = fem.torque_hi / male.torque_hi
    f = body_law.SEX_STRENGTH_FACTOR["female"]
    for i, n in enumerate(fem.hinges):
        assert ratio[i] == pytest.approx(f[body_law.JOINT_GROUP[n.split("_")[0]]])
    assert f["upper"] < f["trunk"] < f["lower"] < 1.0
    np.testing.assert_array_equal(fem.gain_strength, male.gain_strength)  # gains follow size, not sex


@pytest.mark.parametrize("cmd", [["evaluate", "balance", "--trials", "1"],
                                 ["learn", "sample", "balance", "--n", "1", "--out", "{tmp}/ds"],
                                 ["play", "stand-3d", "--out", "{tmp}/p"]])
def test_cli_body_options_out_of_range_exit_2(cmd, tmp_path):
    args = [a.replace("{tmp}", str(tmp_path)) for a in cmd]
    r = _cli(*args, "--height", "1.2")
    assert r.returncode == 2 and r.stderr.startswith("error: ") and "1.50-2.00 m" in r.stderr, r.stderr
    assert not (tmp_path / "ds" / "dataset.json").exists()


def test_perturbed_episodes_use_the_given_body():
    from stuntman.learn.episode import PerturbationBounds, PerturbedStart

    st = PerturbedStart("balance", "terminator2d", np.random.default_rng(0), PerturbationBounds(0.0, 0.02, 0.0),
                        body={"height_m": 1.6, "mass_kg": 50.0, "sex": "female"})
    ch = st.world.characters[0]
    assert ch.mass == pytest.approx(50.0) and ch.info.sex == "female" and ch.info.height_m == 1.6


def test_floor_contact_profile_reaches_the_compiled_contacts():
    from stuntman.sim.world import FLOOR_CONTACTS

    for name, (solref, solimp) in FLOOR_CONTACTS.items():
        w = World([CharacterConfig("skeleton3d")], floor_contact=name)
        m, d = w.model, w.data
        w.reset()
        mujoco.mj_step(m, d, 20)
        rows = [i for i in range(d.ncon) if 0 in (m.geom_bodyid[d.contact.geom1[i]], m.geom_bodyid[d.contact.geom2[i]])]
        assert rows
        np.testing.assert_array_equal(d.contact.solref[rows], np.tile(solref, (len(rows), 1)))
        np.testing.assert_array_equal(d.contact.solimp[rows], np.tile(solimp, (len(rows), 1)))
    with pytest.raises(ValueError, match="valid: stiff, damped"):
        World([CharacterConfig("skeleton3d")], floor_contact="bouncy")
