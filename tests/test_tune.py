"""``stuntman tune`` end to end on a 2D controller with a small budget; a killed search resumes exactly."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from stuntman.control.params import PROVENANCE_KEYS, read_params_file
from stuntman.controllers.standing.balance import BalanceParams
from stuntman.tuning import SpecError, get_path, load_spec, tune

STUNTMAN = [sys.executable, "-m", "stuntman.cli"]
SMALL = ["--generations", "3", "--popsize", "3", "--episodes", "1", "--seed", "5"]


def _small_spec():
    return load_spec("balance-2d").with_overrides(generations=3, popsize=3, episodes=1, seed=5)


def _cli(*args, **kw):
    return subprocess.Popen(STUNTMAN + ["tune", "balance", "--spec", "balance-2d", *SMALL, *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, MUJOCO_GL="egl"), **kw)


def _generations(path):
    try:
        return len(json.loads(path.read_text())["generations"])
    except (OSError, ValueError, KeyError):
        return 0


def test_tune_end_to_end_killed_and_resumed_equals_uninterrupted(tmp_path):
    spec = _small_spec()
    whole = tune(spec, out=tmp_path / "whole.json", workers=1)
    assert whole.generations == 3 and whole.evaluations == 3 * 3 * 1
    # the CLI run, killed (SIGKILL) after its first generation's checkpoint, then resumed
    out, ckpt = tmp_path / "killed.json", tmp_path / "killed.ckpt.json"
    proc = _cli("--out", str(out), "--checkpoint", str(ckpt), "--workers", "1", start_new_session=True)
    deadline = time.monotonic() + 240
    while _generations(ckpt) < 1 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    try:
        os.killpg(proc.pid, signal.SIGKILL)  # the process group this test started
    except ProcessLookupError:
        pass  # it had already finished: the assertion below says so
    proc.communicate()
    done = _generations(ckpt)
    assert 1 <= done < 3 and not out.exists(), "the search must have been killed part-way"
    r = _cli("--out", str(out), "--checkpoint", str(ckpt), "--workers", "2", "--resume")
    stdout, stderr = r.communicate(timeout=300)
    assert r.returncode == 0, stderr
    assert f"generation {done + 1}/3" in stderr and "generation 1/3" not in stderr  # resumed, not restarted
    params, prov = read_params_file(out, BalanceParams)
    assert params == whole.params  # the resumed search found exactly what the uninterrupted one did
    assert prov["score"]["objective"] == whole.best.f and prov["score"]["success_rate"] == whole.best.success_rate
    assert all(prov[k] for k in PROVENANCE_KEYS) and "stuntman tune balance" in prov["command"]
    assert prov["budget"]["episodes"] == 9 and prov["seeds"]["cma"] == 5
    for f in spec.fields:  # tuned values inside their declared bounds, untuned fields untouched
        assert f.lo <= get_path(params, f.path) <= f.hi
    assert params.gains == BalanceParams().gains and params.fail_tilt_deg == BalanceParams().fail_tilt_deg
    assert not ckpt.exists()
    assert str(out) in stdout and "success" in stdout


@pytest.mark.parametrize("args,needle", [
    (["no-such-controller"], "valid: "),
    (["default"], "no tuning specs"),
    (["balance", "--spec", "no-such-spec"], "valid: balance-2d"),
    (["stand-to-step", "--spec", "balance-2d"], "tunes 'balance'"),
    (["balance", "--spec", "balance-2d", "--character", "skeleton3d", "--popsize", "1"], "popsize >= 2"),
    (["balance", "--spec", "balance-2d", "--vary", "--height-range", "1.2-1.9"], "valid range 1.5-2"),
    (["balance", "--spec", "balance-2d", "--vary", "--bmi-range", "30-20"], "LO <= HI"),
    (["balance", "--spec", "balance-2d", "--vary", "--friction-range", "0.6"], "form LO-HI"),
    (["balance", "--spec", "balance-2d", "--vary", "--sexes", "male,robot"], "valid: male, female"),
    (["balance", "--spec", "balance-2d", "--height-range", "1.6-1.8"], "needs --vary"),
    (["balance", "--spec", "balance-2d", "--no-vary", "--sexes", "male"], "not --no-vary"),
    (["balance", "--spec", "balance-2d", "--vary", "--height", "1.7"], "--no-vary"),
    (["balance", "--spec", "balance-2d", "--height", "2.3"], "valid range 1.50-2.00 m"),
    (["balance", "--spec", "balance-2d", "--mass", "200"], "valid: BMI 17-32"),
    (["balance", "--spec", "balance-2d", "--friction", "9"], "valid range"),
    (["balance", "--spec", "balance-2d", "--sex", "robot"], "valid: male, female"),
    (["balance", "--spec", "balance-2d", "--floor-contact", "bouncy"], "valid: "),
])
def test_tune_bad_input_is_one_line_exit_2(args, needle):
    from typer.testing import CliRunner

    from stuntman.cli import app

    r = CliRunner().invoke(app, ["tune", *args])  # in-process: these are refused before anything runs
    assert r.exit_code == 2, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0], r.stderr


def test_tune_refuses_to_overwrite_or_restart_silently(tmp_path):
    spec = _small_spec()
    out = tmp_path / "balance.json"
    out.write_text("{}")
    with pytest.raises(SpecError, match="exists"):
        tune(spec, out=out)
    ckpt = tmp_path / "other.ckpt.json"
    ckpt.write_text("{}")
    with pytest.raises(SpecError, match="--resume"):
        tune(spec, out=tmp_path / "new.json", checkpoint=ckpt)
    with pytest.raises(SpecError, match="not a stuntman tune checkpoint"):
        tune(spec, out=tmp_path / "new.json", checkpoint=ckpt, resume=True)


def test_spec_fields_must_be_real_float_params():
    from stuntman.tuning.spec import from_dict

    base = {"name": "t", "controller": "balance", "character": "terminator2d"}
    with pytest.raises(SpecError, match="no field 'cop_kx'.*valid: gains"):
        from_dict({**base, "fields": {"cop_kx": {"lo": 0, "hi": 1}}})
    with pytest.raises(SpecError, match="only float fields"):
        from_dict({**base, "fields": {"posture_joints": {"lo": 0, "hi": 1}}})
    with pytest.raises(SpecError, match="body"):
        from_dict({**base, "fields": {"cop_kv_s": {"lo": 0.1, "hi": 1}}, "distribution": {"body": {"mass": 1.2}}})
    ok = from_dict({**base, "fields": {"gains[1].kp_per_nm": {"lo": 1, "hi": 3}}})
    assert ok.fields[0].path == "gains[1].kp_per_nm"


def test_locomotion_terms_score_speed_and_drift_and_stay_off_by_default():
    from stuntman.tuning.search import _score
    from stuntman.tuning.spec import from_dict

    base = {"name": "t", "controller": "walk", "character": "skeleton3d",
            "fields": {"stop_speed_m_s": {"lo": 0.1, "hi": 0.8}}}
    # (label, duration_s, horizon_s, reason, (forward, left) travel_m)
    res = [(1, 10.0, 30.0, "ok", (8.0, 0.2)), (-1, 5.0, 30.0, "fell", (2.0, -0.4))]
    plain = from_dict({**base, "objective": {"time_weight": 0.1}})
    assert plain.to_dict()["objective"] == {"time_weight": 0.1}  # old specs and checkpoints read as before
    f0, rate, _ = _score(plain, res)
    assert rate == 0.5 and f0 == -0.5 + 0.1 * ((10.0 / 30.0 + 1.0) / 2)
    loco = from_dict({**base, "objective": {"time_weight": 0.1, "speed_target_m_s": 1.0, "speed_weight": 2.0,
                                            "drift_weight": 0.5}})
    f, _, _ = _score(loco, res)
    speed_err = (abs(8.0 / 10.0 - 1.0) + abs(2.0 / 5.0 - 1.0)) / 2  # 0.2 and 0.6
    assert f == pytest.approx(f0 + 2.0 * speed_err + 0.5 * (0.2 + 0.4) / 2)
    assert loco.to_dict()["objective"]["speed_weight"] == 2.0
    with pytest.raises(SpecError, match="must be >= 0"):
        from_dict({**base, "objective": {"drift_weight": -1.0}})
    with pytest.raises(SpecError, match="valid: time_weight, speed_target_m_s, speed_weight, drift_weight"):
        from_dict({**base, "objective": {"speed": 1.0}})


def test_episode_travel_is_the_com_displacement_in_the_heading_frame():
    import numpy as np

    from stuntman.learn.episode import PerturbationBounds, run_episode

    # stand-to-step's nominal start moves the whole body backward at 0.35 m/s: the COM travels backward
    e = run_episode("stand-to-step", "terminator2d", np.random.default_rng(0), PerturbationBounds(0.0, 0.3, 0.0))
    fwd, left = e.travel_m
    assert fwd < -0.02 and left == 0.0


def test_tied_fields_take_the_value_of_their_field():
    from stuntman.tuning import candidate_params
    from stuntman.tuning.spec import from_dict

    base = {"name": "t", "controller": "balance", "character": "terminator2d"}
    spec = from_dict({**base, "fields": {"cop_kx_m_per_m": {"lo": 1.0, "hi": 3.0,
                                                            "also": ["lateral_cop_ky_m_per_m"]}}})
    p = candidate_params(spec, BalanceParams(), [0.75])
    assert p.cop_kx_m_per_m == 2.5 and p.lateral_cop_ky_m_per_m == 2.5  # the tie moves both
    assert p.cop_kv_s == BalanceParams().cop_kv_s and BalanceParams().lateral_cop_ky_m_per_m != 2.5
    assert spec.to_dict()["fields"]["cop_kx_m_per_m"]["also"] == ["lateral_cop_ky_m_per_m"]  # kept in checkpoints
    with pytest.raises(SpecError, match="only float fields"):
        from_dict({**base, "fields": {"cop_kv_s": {"lo": 0.1, "hi": 1, "also": ["posture_joints"]}}})
    with pytest.raises(SpecError, match="no field 'nope'"):
        from_dict({**base, "fields": {"cop_kv_s": {"lo": 0.1, "hi": 1, "also": ["nope"]}}})
    with pytest.raises(SpecError, match="cop_kv_s is named twice"):
        from_dict({**base, "fields": {"cop_kv_s": {"lo": 0.1, "hi": 1},
                                      "cop_kx_m_per_m": {"lo": 1, "hi": 2, "also": ["cop_kv_s"]}}})


def test_a_list_of_starts_is_cycled_over_a_candidates_episodes():
    from stuntman.tuning.spec import from_dict

    base = {"name": "t", "controller": "kneel-from-back", "character": "terminator2d",
            "fields": {"roll_at_deg": {"lo": 120.0, "hi": 175.0}}}
    spec = from_dict({**base, "distribution": {"episodes": 4, "variant": [None, "relaxed"]}})
    assert [spec.episode_variant(i) for i in range(4)] == [None, "relaxed", None, "relaxed"]
    assert spec.to_dict()["distribution"]["variant"] == [None, "relaxed"]  # kept in checkpoints
    assert from_dict({**base, "distribution": {"variant": "relaxed"}}).episode_variant(3) == "relaxed"
    with pytest.raises(SpecError, match="no start variant 'sitting'; valid: relaxed"):
        from_dict({**base, "distribution": {"variant": [None, "sitting"]}})
    with pytest.raises(SpecError, match="non-empty list"):
        from_dict({**base, "distribution": {"variant": []}})


TINY = dict(generations=2, popsize=4, episodes=2, seed=5)  # 16 episodes of the 2D balance: seconds


def test_vary_draws_a_body_per_episode_reproducibly_per_seed_and_records_it(tmp_path):
    from stuntman.learn.variation import BodyFloorDistribution

    dist = BodyFloorDistribution(height_range_m=(1.6, 1.9), bmi_range=(19.0, 28.0), friction_range=(0.7, 1.1))
    spec = load_spec("balance-2d").with_overrides(**TINY).with_vary(dist)
    a = tune(spec, out=tmp_path / "a.json", workers=1)
    assert sorted(a.bodies) == [(g, k, i) for g in range(2) for k in range(4) for i in range(2)]
    per_episode = {}
    for (g, k, i), b in a.bodies.items():  # what each episode's own record says it ran with
        assert 1.6 <= b.height_m <= 1.9 and 19.0 <= b.bmi <= 28.0 and 0.7 <= b.friction <= 1.1
        per_episode.setdefault((g, i), set()).add(b)
        drawn = spec.episode_body(g, i)
        assert (b.height_m, b.mass_kg, b.sex, b.friction) == pytest.approx(
            (drawn[0]["height_m"], drawn[0]["mass_kg"], drawn[0]["sex"], drawn[1]))
    assert all(len(v) == 1 for v in per_episode.values())  # every candidate of a generation: the same bodies
    assert len({next(iter(v)).height_m for v in per_episode.values()}) == 4  # a different body per episode
    b = tune(spec, out=tmp_path / "b.json", workers=2)  # the same seed, on a process pool
    assert b.bodies == a.bodies and b.params == a.params and b.best.f == a.best.f
    other = spec.with_overrides(seed=6)
    assert other.episode_body(0, 0) != spec.episode_body(0, 0)  # another seed, other bodies
    assert load_spec("balance-2d").with_overrides(**TINY).episode_body(0, 0) == (None, None)  # default body
    _, prov = read_params_file(tmp_path / "a.json", BalanceParams)
    d = prov["distribution"]
    assert d["vary"]["height_range_m"] == [1.6, 1.9] and d["vary"]["friction_range"] == [0.7, 1.1]
    assert d["vary"]["drawn"]["bodies"] == 4 and 1.6 <= d["vary"]["drawn"]["height_m"][0]
    assert "--vary --height-range 1.6-1.9 --bmi-range 19.0-28.0 --friction-range 0.7-1.1" in prov["command"]
    assert prov["spec"]["distribution"]["vary"]["sexes"] == ["male", "female"]


def test_tune_cli_body_and_vary_options_and_a_spec_vary_block(tmp_path):
    from typer.testing import CliRunner

    from stuntman.cli import app

    spec_doc = json.loads((Path(__file__).resolve().parents[1] / "src" / "stuntman" / "tuning" / "specs"
                           / "balance-2d.json").read_text())
    spec_doc["distribution"]["body"] = {}
    spec_doc["distribution"]["vary"] = {"height_range_m": [1.6, 1.7], "sexes": ["female"]}
    path = tmp_path / "varied.json"
    path.write_text(json.dumps(spec_doc))
    small = ["--generations", "1", "--popsize", "2", "--episodes", "2", "--workers", "1"]

    def run(name, *args):
        r = CliRunner().invoke(app, ["tune", "balance", *small, "--out", str(tmp_path / name), *args])
        assert r.exit_code == 0, r.output
        return read_params_file(tmp_path / name, BalanceParams)[1]

    # the spec's vary block, one part of it replaced by the command line
    p = run("spec.json", "--spec", str(path), "--friction-range", "0.8-0.9")
    v = p["distribution"]["vary"]
    assert v["height_range_m"] == [1.6, 1.7] and v["sexes"] == ["female"] and v["friction_range"] == [0.8, 0.9]
    assert v["drawn"]["sexes"] == {"female": 2} and 0.8 <= v["drawn"]["friction"][0] <= v["drawn"]["friction"][1] <= 0.9
    # --no-vary with a fixed body: nothing drawn, the body recorded, and the command reproduces it
    p = run("fixed.json", "--spec", str(path), "--no-vary", "--height", "1.62", "--mass", "55", "--friction", "0.8")
    assert "vary" not in p["distribution"] and p["distribution"]["body"] == {"height_m": 1.62, "mass_kg": 55.0,
                                                                              "friction": 0.8}
    assert "--height 1.62 --mass 55.0 --friction 0.8 --no-vary" in p["command"]
    # a spec's bad vary block or body: one line, exit 2
    for dist, needle in (({"vary": {"height_range_m": [1.0, 1.7]}}, "valid range"),
                         ({"vary": {"heights": [1.6, 1.7]}}, "valid: height_range_m"),
                         ({"vary": {}, "body": {"height_m": 1.7}}, "not both"),
                         ({"body": {"height": 1.7}}, "valid: height_m, mass_kg, sex, friction")):
        bad = dict(spec_doc, distribution={"episodes": 2, **dist})
        path.write_text(json.dumps(bad))
        r = CliRunner().invoke(app, ["tune", "balance", "--spec", str(path), "--out", str(tmp_path / "no.json")])
        lines = r.stderr.strip().splitlines()
        assert r.exit_code == 2 and len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0], r.stderr
    assert not (tmp_path / "no.json").exists()


def test_tune_makes_the_params_folder_and_refuses_unwritable_places_first(tmp_path):
    # a plugin's params/ folder (or stuntman's controllers/params/) does not exist before its first tune
    spec = load_spec("balance-2d").with_overrides(generations=1, popsize=2, episodes=1)
    r = tune(spec, out=tmp_path / "new" / "params" / "balance.json")
    assert r.out.is_file() and not (tmp_path / "new" / "params" / "balance.tune-checkpoint.json").exists()
    (tmp_path / "plain").write_text("")
    for bad, needle in ((tmp_path / "plain" / "b.json", "is a file"), ("/proc/stuntman-b.json", "pseudo filesystem")):
        with pytest.raises(SpecError, match=needle):
            tune(spec, out=bad, on_generation=lambda *a: pytest.fail("ran episodes before refusing"))


def test_a_varied_search_stopped_after_a_generation_resumes_to_the_same_result(tmp_path):
    from stuntman.learn.variation import BodyFloorDistribution

    spec = load_spec("balance-2d").with_overrides(**TINY).with_vary(BodyFloorDistribution(height_range_m=(1.6, 1.9)))
    whole = tune(spec, out=tmp_path / "whole.json", workers=1)

    class Stop(Exception):
        pass

    def stop_after_first(g, cands, best):
        if g == 0:
            raise Stop

    out, ckpt = tmp_path / "part.json", tmp_path / "part.ckpt.json"
    with pytest.raises(Stop):
        tune(spec, out=out, checkpoint=ckpt, workers=1, on_generation=stop_after_first)
    assert ckpt.exists() and not out.exists()
    with pytest.raises(SpecError, match="another search"):  # another distribution: not this search's checkpoint
        tune(spec.with_vary(None), out=out, checkpoint=ckpt, resume=True)
    rest = tune(spec, out=out, checkpoint=ckpt, resume=True, workers=1)
    assert rest.params == whole.params and rest.best.f == whole.best.f
    assert rest.bodies == {k: v for k, v in whole.bodies.items() if k[0] == 1}  # only generation 2 re-ran


def test_a_spec_runs_its_episodes_under_the_limits_it_names():
    """``distribution.limits`` (and ``with_limits``, the CLI's --torque-velocity/--floor-contact) reach every
    episode's world, are validated, go into the spec's dict (the provenance) and the reproducing command."""
    from stuntman.tuning import spec as spec_mod
    from stuntman.tuning.search import command_line

    d = load_spec("balance-2d").to_dict()
    assert "limits" not in d["distribution"]  # a spec without limits reads (and checkpoints) as before
    d["distribution"]["limits"] = {"torque_velocity": False, "floor_contact": "stiff"}
    s = spec_mod.from_dict(d)
    assert s.limit_kwargs() == {"torque_velocity": False, "floor_contact": "stiff"}
    assert s.to_dict()["distribution"]["limits"] == d["distribution"]["limits"]
    assert "--no-torque-velocity --floor-contact stiff" in command_line(s, "balance-2d", None, 1)
    assert s.with_limits(torque_velocity=True).limit_kwargs() == {"torque_velocity": True, "floor_contact": "stiff"}
    for bad, needle in (({"floor_contact": "bouncy"}, "valid: "), ({"torque_velocity": 1}, "true or false"),
                        ({"gravity": 0}, "valid: torque_velocity, floor_contact")):
        d["distribution"]["limits"] = bad
        with pytest.raises(SpecError, match=needle):
            spec_mod.from_dict(d)
    from stuntman.learn.episode import PerturbedStart
    import numpy as np

    st = PerturbedStart("balance", "terminator2d", np.random.default_rng(0), s.perturbation_bounds(), **s.limit_kwargs())
    assert st.world.floor_contact == "stiff" and not np.any(st.ch.info.tv_damping > 0)
