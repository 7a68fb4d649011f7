"""Parameters as data: params dataclasses, params files with provenance, controllers built from params."""

from __future__ import annotations

import dataclasses
import json
import pickle

import numpy as np
import pytest

from stuntman.control.params import (PARAMS_DIR, PROVENANCE_KEYS, FrozenMap, Params, ParamsError, params_name,
                                     read_params_file, write_params_file)
from stuntman.controllers import registry as creg
from stuntman.controllers.chair.planar import Chair2DParams
from stuntman.controllers.chair.skeleton import Chair3DParams
from stuntman.controllers.falling.fall_skeleton import Fall3DParams
from stuntman.controllers.falling.planar import DiveParams, FallParams
from stuntman.controllers.gait.walk_planar import WalkParams
from stuntman.controllers.gait.walk_skeleton import Walk3DParams
from stuntman.controllers.getup.kneel_from_back import KneelFromBackParams
from stuntman.controllers.getup.kneeling import KneelParams, KneelToStandParams
from stuntman.controllers.getup.prone_to_standing import ProneToStandingParams
from stuntman.controllers.getup.rollover import RolloverParams
from stuntman.controllers.standing.balance import Balance, BalanceParams
from stuntman.controllers.standing.default import DefaultParams
from stuntman.controllers.stepping.planar import StepToStand, SteppingParams
from stuntman.controllers.stepping.protective_step import ProtectiveStepParams
from stuntman.controllers.stunts.kip import KipParams
from stuntman.controllers.stunts.plunge_and_roll import PlungeAndRollParams
from stuntman.controllers.stunts.tackle import TackleParams
from stuntman.sim.world import CharacterConfig, World


def _converted():
    """Every registered controller class that declares a params dataclass."""
    return [c for entries in creg.registry().values() for c, _ in entries if c.params_cls is not None]


def _provenance(**kw):
    p = {k: f"test {k}" for k in PROVENANCE_KEYS}
    p.update(kw)
    return p


def test_every_params_file_names_real_fields_and_complete_provenance():
    by_name = {}
    for cls in _converted():
        by_name.setdefault(params_name(cls), []).append(cls)
    files = sorted(PARAMS_DIR.glob("*.json"))
    for path in files:
        assert path.stem in by_name, f"{path.name}: no controller with params name {path.stem!r}"
        for cls in by_name[path.stem]:
            params, prov = read_params_file(path, cls.params_cls)  # raises on unknown fields / provenance gaps
            assert isinstance(params, cls.params_cls)
            assert all(prov[k] not in (None, "", [], {}) for k in PROVENANCE_KEYS)
            assert json.loads(path.read_text())["controller"] == cls.name


def test_params_names_are_unique_per_params_class():
    seen = {}
    for cls in _converted():
        other = seen.setdefault(params_name(cls), cls)
        assert other.params_cls is cls.params_cls, f"{params_name(cls)}: two params classes share one file name"


@pytest.mark.parametrize("pcls", [BalanceParams, SteppingParams, DefaultParams, WalkParams, Walk3DParams,
                                  Chair2DParams, Chair3DParams, FallParams, DiveParams, Fall3DParams,
                                  KneelParams, KneelToStandParams, KneelFromBackParams, ProtectiveStepParams,
                                  RolloverParams, ProneToStandingParams, KipParams, PlungeAndRollParams,
                                  TackleParams])
def test_params_round_trip_and_stay_immutable(pcls):
    p = pcls()
    assert pcls.from_json(p.to_json()) == p
    assert pickle.loads(pickle.dumps(p)) == p
    hash(p)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.fail_tilt_deg = 1.0
    for f in dataclasses.fields(p):  # nested tables are tuples / frozen maps, never lists or dicts
        assert not isinstance(getattr(p, f.name), (list, dict, np.ndarray)), f.name


def test_unknown_field_is_one_line_naming_the_valid_ones(tmp_path):
    with pytest.raises(ParamsError) as e:
        BalanceParams().replace(cop_kx=2.0)
    msg = str(e.value)
    assert "\n" not in msg and "cop_kx" in msg and "cop_kx_m_per_m" in msg and "valid:" in msg
    path = tmp_path / "balance.json"
    path.write_text(json.dumps({"controller": "balance", "params": {"no_such_field": 1.0},
                                "provenance": _provenance()}))
    with pytest.raises(ParamsError, match="no_such_field.*valid: gains"):
        read_params_file(path, BalanceParams)
    path.write_text(json.dumps({"controller": "balance", "params": {"gains": [{"joint": "*", "kp": 1}]},
                                "provenance": _provenance()}))
    with pytest.raises(ParamsError, match="kp.*valid: joint, kp_per_nm, kv_per_nm"):
        read_params_file(path, BalanceParams)


def test_types_are_kept_and_checked():
    p = SteppingParams.from_dict({"s2s_roll_iters": 10, "lift_m": 1, "stand_deg": {"knee_flexion": 7}})
    assert type(p.s2s_roll_iters) is int and type(p.lift_m) is float
    assert isinstance(p.stand_deg, FrozenMap) and p.stand_deg["knee_flexion"] == 7.0
    with pytest.raises(ParamsError, match="integer"):
        SteppingParams.from_dict({"s2s_roll_iters": 1.5})
    with pytest.raises(ParamsError, match="number"):
        SteppingParams.from_dict({"lift_m": "high"})


def test_incomplete_provenance_is_refused(tmp_path):
    path = tmp_path / "balance.json"
    prov = _provenance()
    del prov["seeds"]
    with pytest.raises(ParamsError, match="provenance lacks seeds"):
        write_params_file(path, "balance", BalanceParams(), prov)
    path.write_text(json.dumps({"controller": "balance", "params": {}, "provenance": prov}))
    with pytest.raises(ParamsError, match="provenance lacks seeds"):
        read_params_file(path, BalanceParams)


def test_params_file_is_a_diff_and_is_not_overwritten(tmp_path):
    path = tmp_path / "balance.json"
    p = BalanceParams().replace(cop_kv_s=0.5)
    write_params_file(path, "balance", p, _provenance())
    assert json.loads(path.read_text())["params"] == {"cop_kv_s": 0.5}
    assert read_params_file(path, BalanceParams)[0] == p
    with pytest.raises(ParamsError, match="exists"):
        write_params_file(path, "balance", p, _provenance())


def test_controller_uses_its_params():
    world = World([CharacterConfig(kind="terminator2d", name="c0")])
    info = world.characters[0].info
    default = Balance(info)
    assert default.params == BalanceParams()
    stiff = Balance(info, params={"gains": [{"joint": "*", "kp_per_nm": 8.0, "kv_per_nm": 0.3}]})
    hips = [i for i, n in enumerate(info.hinges) if n.startswith("hip_")]
    ankles = [i for i, n in enumerate(info.hinges) if n.startswith("ankle_")]
    assert np.allclose(stiff.kp[hips], 2 * default.kp[hips])  # the "*" row doubled
    assert np.allclose(stiff.kp[ankles], 4 * default.kp[ankles])  # the ankle row is gone: "*" (8.0) vs 2.0
    s = _sensed(world)[0]
    assert "R(q):trunk_tilt<30deg" in default.perf.report(s, None)
    loose = Balance(info, params=BalanceParams().replace(fail_tilt_deg=5.0))
    assert "R(q):trunk_tilt<5deg" in loose.perf.report(s, None) and "R(q):trunk_tilt<30deg" in Balance.perf.report(s, None)
    s2s = creg.make("step-to-stand", info, params={"s2s_together_m": 0.2})
    assert isinstance(s2s, StepToStand) and s2s.params.s2s_together_m == 0.2
    assert "ankles_within_0.2m" in s2s.explain_post(_sensed(world)[0])
    with pytest.raises(ParamsError, match="valid:"):
        Balance(info, params={"cop_kx": 1.0})
    with pytest.raises(ParamsError, match="valid: gains"):
        creg.make("default", info, params={"x": 1.0})
    with pytest.raises(ValueError, match="declares no params"):  # a composite: its children hold its tunables
        creg.make("stand", info, params={"x": 1.0})


def test_subclass_conditions_survive_other_params():
    from stuntman.control import conditions as C

    class Cautious(Balance):
        name = "cautious-test"
        builtin = False
        pre = C.commanded("cautious-test")

    world = World([CharacterConfig(kind="terminator2d", name="c0")])
    c = Cautious(world.characters[0].info, params=BalanceParams().replace(fail_tilt_deg=5.0))
    assert c.pre is Cautious.pre  # its own pre-condition is kept ...
    assert "R(q):trunk_tilt<5deg" in c.perf.report(_sensed(world)[0], None)  # ... the inherited perf follows params


def _sensed(world):
    from stuntman.sim.sensors import SensorSuite

    return SensorSuite(world).update()[0], None


def test_no_controller_module_keeps_tunables_as_globals():
    """Every module of stuntman.controllers (found, not listed: a new one is checked too) keeps its numbers in
    params dataclasses, never as module-level names."""
    import ast
    import importlib
    import inspect
    import pkgutil

    import stuntman.controllers as pkg

    allowed = {"CONTROL_DT_S"}  # imported from sim.constants where used; never a tunable
    modules = [importlib.import_module(m.name) for m in pkgutil.walk_packages(pkg.__path__, prefix=f"{pkg.__name__}.")
               if not m.name.endswith(".registry")  # every family folder's modules, recursively, but
               and m.name != f"{pkg.__name__}.learned.policy_file"]  # the policy-file format (its versions)
    assert len(modules) >= 20
    for mod in modules:
        tree = ast.parse(inspect.getsource(mod))
        for node in tree.body:
            targets = node.targets if isinstance(node, ast.Assign) else [node.target] if isinstance(node, ast.AnnAssign) else []
            for t in targets:
                numbers = [c for c in ast.walk(node) if isinstance(c, ast.Constant)
                           and isinstance(c.value, (int, float)) and not isinstance(c.value, bool) and c.value != 0]
                if isinstance(t, ast.Name) and numbers:  # a module-level name holding numbers: a tunable
                    assert t.id in allowed, f"{mod.__name__}.{t.id} is a module-level tunable"


def test_params_base_is_what_converted_classes_use():
    for cls in _converted():
        assert issubclass(cls.params_cls, Params) and dataclasses.is_dataclass(cls.params_cls)
        assert cls.params_cls.__dataclass_params__.frozen
