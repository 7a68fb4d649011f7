"""Learned-policy files: the observation and action specs a policy was trained with, and its ONNX file.

A policy file is an ONNX model with one input ``obs`` (float32, shape ``[batch, n_obs]``) and one output
``action`` (float32, ``[batch, nu]``), and a metadata block in the model's ``metadata_props`` (string keys
and values; nothing in it is executed and nothing is unpickled):

``format``              ``stuntman-policy/1``
``character``           the character kind it drives (``terminator2d``, ``skeleton3d``)
``skill``               the goal it serves, as the name of the hand-written controller for it (``balance``)
``observation``         JSON: ``{"spec": "stuntman-relative-features", "version": 1, "feature_spec": 2,
                        "names": [...]}`` - the learned-feature vector of ``stuntman.sim.features``
                        (heading frame) in body-relative units (``stuntman.controllers.learned.observation``:
                        lengths per leg length, rates and speeds per pendulum frequency and speed); any
                        normalisation is inside the ONNX graph. Files of the earlier absolute-unit spec
                        (``stuntman-features``) are refused with a message naming the expected version
``action``              JSON: ``{"spec": "pd-offset", "version": 1, "pose": "stand", "scale_rad": 0.5,
                        "gains": "balance", "joints": [...]}`` (see ``PDOffsetAction``)
``provenance``          JSON: library, algorithm, steps, seed, wall time, machine, versions, environment id

``load_policy`` checks the metadata against the character it is asked to drive and refuses a mismatch with a
one-line ``PolicyFileError`` that names what differs.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from stuntman.control.controller import Command, gain_vectors
from stuntman.controllers.learned.observation import (OBSERVATION_SPEC, OBSERVATION_SPEC_VERSION, RelativeObservation,
                                                      observation_names, observation_spec)

FORMAT = "stuntman-policy/1"
ACTION_SPEC = "pd-offset"
ACTION_SPEC_VERSION = 1
INPUT_NAME = "obs"
OUTPUT_NAME = "action"
GAIN_TABLES = ("balance",)  # named gain tables an action spec may use (see gain_table)
POSES = ("stand",)


class PolicyFileError(ValueError):
    pass


def gain_table(name: str):
    """The servo gain table named in an action spec (the hand-written controllers' own tables)."""
    if name == "balance":
        from stuntman.controllers.standing.balance import BalanceParams

        return BalanceParams().gains  # the servo gains of balance's defaults
    raise PolicyFileError(f"unknown gain table {name!r}; valid: {', '.join(GAIN_TABLES)}")


def action_spec(info, scale_rad: float, pose: str = "stand", gains: str = "balance") -> dict:
    return {"spec": ACTION_SPEC, "version": ACTION_SPEC_VERSION, "pose": pose, "scale_rad": float(scale_rad),
            "gains": gains, "joints": list(info.hinges)}


class PDOffsetAction:
    """Action spec ``pd-offset/1``: an action ``a`` in [-1, 1]^nu (clipped) is a PD target offset
    ``scale_rad * a`` around the pose ``pose``, clipped to the joint ranges, driven by the position servos
    with the gain table ``gains``. The actuators clamp every torque to the strength table, exactly as for
    the hand-written controllers (the same ``ActuatorBank`` path)."""

    def __init__(self, info, spec: dict):
        if spec.get("spec") != ACTION_SPEC or spec.get("version") != ACTION_SPEC_VERSION:
            raise PolicyFileError(f"action spec {spec.get('spec')!r}/{spec.get('version')!r} is not supported; "
                                  f"valid: {ACTION_SPEC}/{ACTION_SPEC_VERSION}")
        if list(spec.get("joints", [])) != list(info.hinges):
            raise PolicyFileError(f"action joints ({len(spec.get('joints', []))}) differ from this character's "
                                  f"{len(info.hinges)} hinges")
        if spec.get("pose") not in POSES:
            raise PolicyFileError(f"unknown action pose {spec.get('pose')!r}; valid: {', '.join(POSES)}")
        self.spec = spec
        self.scale = float(spec["scale_rad"])
        self.q0 = info.pose_vector(spec["pose"])
        self.lo, self.hi = info.range_rad[:, 0].copy(), info.range_rad[:, 1].copy()
        kp, kv = gain_vectors(info, gain_table(spec["gains"]))
        self.target = self.q0.copy()
        self.cmd = Command("pd", self.target, kp, kv)
        self.nu = info.nu
        self._a = np.zeros(info.nu)

    def command(self, action: np.ndarray) -> Command:
        """The servo command for one action (the same Command object every call; its target is updated in
        place, no allocation per tick)."""
        a, t = self._a, self.target
        np.clip(np.reshape(action, self.nu), -1.0, 1.0, out=a)
        np.multiply(a, self.scale, out=t)
        t += self.q0
        np.clip(t, self.lo, self.hi, out=t)
        return self.cmd


def metadata_block(info, skill: str, action: dict, provenance: dict) -> dict[str, str]:
    """The ``metadata_props`` of a policy file for character ``info``."""
    return {"format": FORMAT, "character": info.kind, "skill": skill,
            "observation": json.dumps(observation_spec(info)), "action": json.dumps(action),
            "provenance": json.dumps(provenance, sort_keys=True)}


def read_metadata(path: str | Path) -> dict:
    """The metadata block of a policy file, JSON fields decoded. Reads the ONNX file with onnxruntime."""
    path = Path(path)
    if not path.is_file():
        raise PolicyFileError(f"policy file {str(path)!r} does not exist")
    sess = _session(path)
    return _decode(path, sess.get_modelmeta().custom_metadata_map)


def _session(path: Path | bytes, label: str | None = None):
    """An onnxruntime session of a policy file (a path, or its bytes: a bundle member)."""
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1  # one small MLP per tick: threads only add overhead
    opts.inter_op_num_threads = 1
    src = path if isinstance(path, bytes) else str(path)
    try:
        return ort.InferenceSession(src, sess_options=opts, providers=["CPUExecutionProvider"])
    except Exception as e:  # noqa: BLE001 - any parse failure means: not an ONNX model
        raise PolicyFileError(f"{label or path} is not a readable ONNX model ({type(e).__name__}: "
                              f"{str(e).splitlines()[0] if str(e) else ''})") from None


def _decode(path: Path, props: dict) -> dict:
    if props.get("format") != FORMAT:
        raise PolicyFileError(f"{path} is not a stuntman policy file (metadata format {FORMAT} expected, "
                              f"found {props.get('format')!r})")
    meta = dict(props)
    for key in ("observation", "action", "provenance"):
        try:
            meta[key] = json.loads(props[key])
        except (KeyError, json.JSONDecodeError):
            raise PolicyFileError(f"{path}: metadata field {key!r} is missing or not JSON") from None
    return meta


class Policy:
    """A loaded, checked policy: ``act(obs) -> action`` through onnxruntime."""

    def __init__(self, path: Path, session, meta: dict, info):
        self.path, self.session, self.meta = path, session, meta
        self.observe = RelativeObservation(info)  # sensors -> the observation this policy was trained on
        self.action = PDOffsetAction(info, meta["action"])
        self._x = np.zeros((1, len(meta["observation"]["names"])), dtype=np.float32)
        self._feed = {INPUT_NAME: self._x}
        self._out = [OUTPUT_NAME]

    def act(self, obs: np.ndarray) -> np.ndarray:
        self._x[0] = obs
        return self.session.run(self._out, self._feed)[0][0]


def load_policy(path: str | Path, info, skill: str | None = None) -> Policy:
    """Load a policy file to drive character ``info`` (and serve ``skill``, if given); refuses a file made
    for another character, skill, observation or action spec with a ``PolicyFileError``."""
    path = Path(path)
    if not path.is_file():
        raise PolicyFileError(f"policy file {str(path)!r} does not exist")
    return _checked(_session(path), path, info, skill)


def load_policy_bytes(data: bytes, label: str, info, skill: str | None = None) -> Policy:
    """``load_policy`` for a policy file's bytes (e.g. a bundle member, checked before it is written)."""
    return _checked(_session(data, label), Path(label), info, skill)


def _checked(sess, path: Path, info, skill: str | None) -> Policy:
    meta = _decode(path, sess.get_modelmeta().custom_metadata_map)
    if meta.get("character") != info.kind:
        raise PolicyFileError(f"{path.name} was trained for character {meta.get('character')!r}, not {info.kind!r}")
    if skill is not None and meta.get("skill") != skill:
        raise PolicyFileError(f"{path.name} serves skill {meta.get('skill')!r}, not {skill!r}")
    obs = meta["observation"]
    if obs.get("spec") != OBSERVATION_SPEC or obs.get("version") != OBSERVATION_SPEC_VERSION:
        seen = f"{obs.get('spec')!r}" + (f" version {obs['version']!r}" if "version" in obs else "")
        raise PolicyFileError(f"{path.name} observes {seen} (feature spec {obs.get('feature_spec')!r}); "
                              f"this stuntman's policies observe {OBSERVATION_SPEC} "
                              f"version {OBSERVATION_SPEC_VERSION} (body-relative units): re-train and export it "
                              f"(examples/policy-balance)")
    names = observation_names(info)
    if obs.get("names") != names:
        raise PolicyFileError(f"{path.name} was trained on other features ({len(obs.get('names') or [])} names) "
                              f"than this character has ({len(names)} in {OBSERVATION_SPEC} version "
                              f"{OBSERVATION_SPEC_VERSION})")
    ins, outs = sess.get_inputs(), sess.get_outputs()
    if [i.name for i in ins] != [INPUT_NAME] or [o.name for o in outs] != [OUTPUT_NAME]:
        raise PolicyFileError(f"{path.name} must have one input {INPUT_NAME!r} and one output {OUTPUT_NAME!r}; "
                              f"it has inputs {[i.name for i in ins]} and outputs {[o.name for o in outs]}")
    pol = Policy(path, sess, meta, info)
    probe = pol.act(np.zeros(len(obs["names"]), dtype=np.float32))
    if probe.shape != (info.nu,):
        raise PolicyFileError(f"{path.name} outputs {probe.shape[0] if probe.ndim else 0} actions; "
                              f"{info.kind} has {info.nu} joints")
    return pol


def policy_sha256(path: str | Path) -> str:
    import hashlib

    return hashlib.sha256(Path(path).read_bytes()).hexdigest()
