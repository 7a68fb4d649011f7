"""PolicyController: the committed ONNX policy in a scenario, in evaluation and sampling; refusals."""

from __future__ import annotations

import numpy as np
import pytest

import stuntman
from stuntman.controllers import registry as creg
from stuntman.controllers.learned.policy_balance import PolicyBalance, policy_controller_class
from stuntman.controllers.learned.policy_file import PolicyFileError, load_policy, read_metadata
from stuntman.learn.episode import PerturbationBounds, run_episode
from stuntman.scenarios.base import Scenario
from stuntman.sim.features import BODY_FLOOR_FEATURES
from stuntman.sim.world import CharacterConfig, World

POLICY = PolicyBalance.policy_path()


def _info(kind):
    return World([CharacterConfig(kind)]).characters[0].info


def test_committed_policy_runs_in_a_scenario_with_a_clean_audit():
    sc = Scenario(name="policy-balance-test", description="the learned balance policy under a small push",
                  characters=[CharacterConfig("terminator2d", "c0")], duration_s=3.0,
                  pools={"c0": ["policy-balance", "default"]}, script=["1.0 push 60 forward 0.2"])
    r = stuntman.run(sc, seed=0, write=False)
    c0 = r.summary["characters"]["c0"]
    assert r.ok and c0["sequence"][0] == "policy-balance"
    assert c0["audit"]["clean"], c0["audit"]
    assert c0["audit"]["peak_torque_ratio"] <= 1.0 + 1e-9
    assert c0["audit"]["external_force_outside_perturbations"] == 0.0


def test_policy_file_for_another_character_is_refused():
    with pytest.raises(PolicyFileError) as e:
        load_policy(POLICY, _info("skeleton3d"))
    msg = str(e.value)
    assert "\n" not in msg and "terminator2d" in msg and "skeleton3d" in msg
    with pytest.raises(ValueError, match="does not support"):  # nor can the named controller be made for it
        PolicyBalance(_info("skeleton3d"))


def test_policy_file_with_another_observation_spec_is_refused(tmp_path):
    data = POLICY.read_bytes()
    assert data.count(b"stuntman-relative-features") == 1
    bad = tmp_path / "other-obs.onnx"
    bad.write_bytes(data.replace(b"stuntman-relative-features", b"stuntman-relative-featurez"))  # same length
    with pytest.raises(PolicyFileError, match="observes 'stuntman-relative-featurez'"):
        load_policy(bad, _info("terminator2d"))
    # a policy file of the earlier absolute-unit spec is refused with one line naming the expected version
    new = b'"spec": "stuntman-relative-features", "version": 1,'
    old = b'"spec": "stuntman-features",'
    assert data.count(new) == 1
    absolute = tmp_path / "absolute-units.onnx"
    absolute.write_bytes(data.replace(new, old + b" " * (len(new) - len(old))))  # JSON whitespace: same length
    with pytest.raises(PolicyFileError) as e:
        load_policy(absolute, _info("terminator2d"))
    msg = str(e.value)
    assert "\n" not in msg and "'stuntman-features'" in msg and "stuntman-relative-features version 1" in msg
    junk = tmp_path / "junk.onnx"
    junk.write_bytes(b"not a model")
    with pytest.raises(PolicyFileError, match="not a readable ONNX model"):
        load_policy(junk, _info("terminator2d"))
    with pytest.raises(PolicyFileError, match="does not exist"):
        load_policy(tmp_path / "missing.onnx", _info("terminator2d"))


def test_metadata_records_specs_and_provenance():
    meta = read_metadata(POLICY)
    assert meta["character"] == "terminator2d" and meta["skill"] == "balance"
    obs = meta["observation"]
    assert obs["spec"] == "stuntman-relative-features" and obs["version"] == 1 and obs["feature_spec"] == 2
    assert len(obs["names"]) == 49 + len(BODY_FLOOR_FEATURES) and "com_z/leg" in obs["names"]
    assert meta["action"]["spec"] == "pd-offset" and len(meta["action"]["joints"]) == 13
    prov = meta["provenance"]
    for key in ("library", "algorithm", "steps", "seed", "wall_time_s", "machine", "command", "commit", "bodies"):
        assert key in prov, key
    assert prov["algorithm"] and prov["steps"] >= 0 and prov["library"].startswith(("stable-baselines3", "scikit-learn"))
    assert prov["behaviour_cloning"]["steps"] > 0 and prov["bodies"].startswith("drawn per episode")


def test_policy_commands_stay_inside_joint_ranges_and_go_through_pd():
    info = _info("terminator2d")
    ctrl = creg.make("policy-balance", info)
    act = ctrl.policy.action
    for a in (np.full(info.nu, 5.0), np.full(info.nu, -5.0)):  # clipped to [-1, 1], then to the ranges
        cmd = act.command(a)
        assert cmd.mode == "pd"
        assert np.all(cmd.target >= info.range_rad[:, 0] - 1e-12) and np.all(cmd.target <= info.range_rad[:, 1] + 1e-12)
        assert np.all(np.abs(cmd.target - np.clip(act.q0, info.range_rad[:, 0], info.range_rad[:, 1]))
                      <= act.scale + 1e-12)


def test_factory_makes_a_controller_class_from_a_file():
    cls = policy_controller_class(POLICY, "my-balance-policy")
    assert cls.name == "my-balance-policy" and cls.characters == ("terminator2d",)
    assert cls.post is PolicyBalance.post and cls.default_pool is False
    ctrl = cls(_info("terminator2d"))
    assert ctrl.provenance["library"] == read_metadata(POLICY)["provenance"]["library"]


def test_policy_is_evaluated_and_sampled_like_any_controller(tmp_path):
    from stuntman.learn.sampling import load, sample

    e = run_episode("policy-balance", "terminator2d", np.random.default_rng(0), PerturbationBounds())
    assert e.label in (-1, 1) and e.audit_clean and e.features.shape == (49 + len(BODY_FLOOR_FEATURES),)  # the sampler sees spec 2
    rep = sample("policy-balance", "terminator2d", n=3, out=tmp_path / "ds", workers=1, chunk=3)
    ds = load(rep.out)
    assert ds.n == 3 and set(np.unique(ds.y)) <= {-1, 1}


def test_policies_are_not_in_default_pools():
    assert "policy-balance" in creg.names("terminator2d")
    assert "policy-balance" not in creg.pool_names("terminator2d")
    assert "balance" in creg.pool_names("terminator2d")


def test_bundle_round_trip_carries_the_policy_file(tmp_path):
    import json
    import zipfile

    from stuntman.bundle import POLICY_MEMBER, BundleError, export_bundle, import_bundle

    out = export_bundle("policy-balance", tmp_path / "policy-balance.zip", author="test")
    with zipfile.ZipFile(out) as z:
        manifest = json.loads(z.read("bundle.json"))
        assert z.read(POLICY_MEMBER) == POLICY.read_bytes()
    assert manifest["characters"] == ["terminator2d"] and manifest["policy"]["skill"] == "balance"
    assert manifest["policy"]["provenance"]["seed"] == read_metadata(POLICY)["provenance"]["seed"]
    dest, _, warnings = import_bundle(out, store=tmp_path / "store")
    assert (dest / POLICY_MEMBER).read_bytes() == POLICY.read_bytes() and warnings == []
    cls = policy_controller_class(dest / POLICY_MEMBER, "imported-balance")  # the imported file runs
    assert cls(_info("terminator2d")).policy.meta["skill"] == "balance"

    # a bundle whose policy member was swapped for one made for another observation spec (hash updated, so
    # only the policy check can catch it) is refused, and nothing is written
    bad = tmp_path / "bad.zip"
    swapped = POLICY.read_bytes().replace(b"stuntman-relative-features", b"stuntman-relative-featurez")
    import hashlib

    manifest["files"][POLICY_MEMBER] = hashlib.sha256(swapped).hexdigest()
    with zipfile.ZipFile(bad, "w") as z:
        z.writestr("bundle.json", json.dumps(manifest))
        z.writestr(POLICY_MEMBER, swapped)
    store = tmp_path / "store2"
    with pytest.raises(BundleError, match="policy is refused"):
        import_bundle(bad, store=store)
    assert not store.exists() or not any(store.iterdir())


def test_observation_is_body_relative():
    """The same standing state on a short light and a tall heavy body gives nearly the same observation
    (lengths per leg length), while the raw features differ by the bodies' size."""
    from stuntman.controllers.learned.observation import RelativeObservation, observation_names
    from stuntman.sim.features import feature_names, features
    from stuntman.sim.sensors import SensorSuite

    obs, raw = [], []
    for body in ({"height_m": 1.55, "mass_kg": 18.5 * 1.55 ** 2, "sex": "male"},
                 {"height_m": 1.95, "mass_kg": 30.0 * 1.95 ** 2, "sex": "male"}):  # one sex: same proportions
        world = World([CharacterConfig("terminator2d", "c0", **body)])
        world.reset(np.random.default_rng(0))
        suite = SensorSuite(world)
        suite.update()
        s = suite.update()[0]
        info = world.characters[0].info
        assert observation_names(info) == RelativeObservation(info).names
        obs.append(RelativeObservation(info)(s))
        raw.append(features(s))
    names = observation_names(_info("terminator2d"))
    for n in ("com_z/leg", "pelvis_z/leg", "head_z/leg"):
        i = names.index(n)
        assert abs(obs[0][i] - obs[1][i]) < 0.04 * obs[1][i], (n, obs[0][i], obs[1][i])
        j = feature_names(_info("terminator2d")).index(n.split("/")[0])
        assert raw[1][j] > 1.15 * raw[0][j]  # absolute heights differ by the bodies' size


@pytest.mark.parametrize("body", [{"height_m": 1.55, "mass_kg": 18.5 * 1.55 ** 2, "sex": "female"},
                                  {"height_m": 1.95, "mass_kg": 30.0 * 1.95 ** 2, "sex": "male"}])
def test_committed_policy_balances_the_extreme_bodies(body):
    """Trained over drawn bodies: on both corners of the distribution it reaches balance's post-conditions
    after the evaluation's perturbation wherever the hand-written ``balance`` does from the same draws (the
    policy trained on the default body alone fell on most drawn bodies)."""
    bounds = PerturbationBounds(force_max_n=40.0, duration_s=0.3, target_offset_rad=0.03)  # evaluate's defaults
    labels = {c: [run_episode(c, "terminator2d", np.random.default_rng(k), bounds, body=body).label
                  for k in range(4)] for c in ("policy-balance", "balance")}
    assert labels["balance"].count(1) >= 2, labels
    assert all(p == 1 for p, b in zip(labels["policy-balance"], labels["balance"]) if b == 1), labels


def test_evaluate_refuses_an_unusable_policy_file_in_one_line(tmp_path, monkeypatch):
    """A learned controller whose policy file is not a usable stuntman policy (here not ONNX at all; an
    old absolute-unit file the same way): ``stuntman evaluate`` prints one ``error:`` line naming the file
    and exits 2, no traceback."""
    from typer.testing import CliRunner

    from stuntman.cli import app
    from stuntman.controllers.learned.policy_balance import PolicyBalance

    bad = tmp_path / "balance2d.onnx"
    bad.write_bytes(b"not an onnx model")
    monkeypatch.setattr(PolicyBalance, "policy_file", str(bad))
    r = CliRunner().invoke(app, ["evaluate", "policy-balance", "--trials", "1"])
    assert r.exit_code == 2, r.output
    err = [ln for ln in r.output.splitlines() if ln.startswith("error:")]
    assert len(err) == 1 and "balance2d.onnx" in err[0], r.output
    assert "Traceback" not in r.output
