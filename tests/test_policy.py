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
    assert data.count(b"stuntman-features") == 1
    bad = tmp_path / "other-obs.onnx"
    bad.write_bytes(data.replace(b"stuntman-features", b"stuntman-featurez"))  # same length: valid protobuf
    with pytest.raises(PolicyFileError, match="observes 'stuntman-featurez'"):
        load_policy(bad, _info("terminator2d"))
    junk = tmp_path / "junk.onnx"
    junk.write_bytes(b"not a model")
    with pytest.raises(PolicyFileError, match="not a readable ONNX model"):
        load_policy(junk, _info("terminator2d"))
    with pytest.raises(PolicyFileError, match="does not exist"):
        load_policy(tmp_path / "missing.onnx", _info("terminator2d"))


def test_metadata_records_specs_and_provenance():
    meta = read_metadata(POLICY)
    assert meta["character"] == "terminator2d" and meta["skill"] == "balance"
    assert meta["observation"]["feature_spec"] == 1 and len(meta["observation"]["names"]) == 49
    assert meta["action"]["spec"] == "pd-offset" and len(meta["action"]["joints"]) == 13
    prov = meta["provenance"]
    for key in ("library", "algorithm", "steps", "seed", "wall_time_s", "machine"):
        assert key in prov, key
    assert prov["algorithm"] and prov["steps"] >= 0 and prov["library"].startswith("stable-baselines3")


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
    assert ctrl.provenance["library"].startswith("stable-baselines3")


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
    swapped = POLICY.read_bytes().replace(b"stuntman-features", b"stuntman-featurez")
    import hashlib

    manifest["files"][POLICY_MEMBER] = hashlib.sha256(swapped).hexdigest()
    with zipfile.ZipFile(bad, "w") as z:
        z.writestr("bundle.json", json.dumps(manifest))
        z.writestr(POLICY_MEMBER, swapped)
    store = tmp_path / "store2"
    with pytest.raises(BundleError, match="policy is refused"):
        import_bundle(bad, store=store)
    assert not store.exists() or not any(store.iterdir())
