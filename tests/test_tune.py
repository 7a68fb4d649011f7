"""``stuntman tune`` end to end on a 2D controller with a small budget; a killed search resumes exactly."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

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
