"""Behaviour cloning + DAgger of ``balance`` over drawn bodies and floors, with scikit-learn; no torch.

    OMP_NUM_THREADS=1 python examples/policy-balance/clone.py --out runs/policy-balance-clone

The imitation stage of ``train.py`` without PPO, for a machine without the ``[rl]`` extra's torch (it needs
only the core install plus ``onnx``, which is in ``[rl]``):

1. The hand-written ``balance`` acts in ``stuntman/Balance2D-v0`` for ``--imitate-steps`` ticks, each
   episode on a body and floor drawn from ``evaluate --vary``'s distribution (``--no-vary``: the default
   body); its servo targets are the labels (the environment's action spec).
2. An MLP (``HIDDEN`` tanh layers, the architecture of ``train.py``'s PPO actor) is fitted to them
   (mean squared error, Adam; ``sklearn.neural_network.MLPRegressor``) on observations standardised with
   the data's mean and variance (plus ``OBS_VAR_FLOOR``, clipped to +-``OBS_CLIP``).
3. ``--dagger-rounds`` times: the fitted policy acts for ``--dagger-steps`` ticks, ``balance`` labels the
   states it visits, and the MLP is refitted on everything so far (DAgger, Ross et al. 2011).
4. The policy file ``<out>/balance2d.onnx``: standardisation -> MLP -> clip to [-1, 1] as an ONNX graph
   with stuntman's metadata block (character, observation and action specs, provenance: command, commit,
   seed, data size, timings). The exported graph is checked against the fitted model.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from imitation import ENV_ID, imitation_data  # noqa: E402 - beside this script

KIND = "terminator2d"
SKILL = "balance"
HIDDEN = (64, 64)
OBS_VAR_FLOOR = 1e-4  # added to the observation variance: near-constant features are not blown up
OBS_CLIP = 10.0
MLP_KWARGS = dict(activation="tanh", solver="adam", alpha=1e-5, batch_size=256, learning_rate_init=1e-3,
                  max_iter=80, tol=1e-7, n_iter_no_change=12, shuffle=True)
IMITATE_STEPS = 30_000
DAGGER_ROUNDS = 4
DAGGER_STEPS = 10_000


class Cloned:
    """Standardisation + fitted MLP: ``act(obs) -> action`` (clipped to [-1, 1])."""

    def __init__(self, mean: np.ndarray, var: np.ndarray, mlp):
        self.mean, self.inv_std, self.mlp = mean, 1.0 / np.sqrt(var), mlp

    def norm(self, obs: np.ndarray) -> np.ndarray:
        return np.clip((obs - self.mean) * self.inv_std, -OBS_CLIP, OBS_CLIP)

    def __call__(self, o: np.ndarray) -> np.ndarray:
        return np.clip(self.mlp.predict(self.norm(o[None]))[0], -1.0, 1.0).astype(np.float32)


def fit(obs: np.ndarray, acts: np.ndarray, seed: int) -> tuple[Cloned, float]:
    from sklearn.neural_network import MLPRegressor

    mean, var = obs.mean(axis=0), obs.var(axis=0) + OBS_VAR_FLOOR
    mlp = MLPRegressor(hidden_layer_sizes=HIDDEN, random_state=seed, **MLP_KWARGS)
    pol = Cloned(mean, var, mlp)
    mlp.fit(pol.norm(obs), acts)
    mse = float(np.mean((np.clip(mlp.predict(pol.norm(obs)), -1, 1) - acts) ** 2))
    return pol, mse


def to_onnx(pol: Cloned, out: Path, provenance: dict) -> Path:
    """Write the policy file (see the module docstring) and check it against ``pol``."""
    import onnx
    import onnxruntime as ort
    from onnx import TensorProto, helper, numpy_helper

    import gymnasium

    from stuntman.controllers.learned.policy_file import INPUT_NAME, OUTPUT_NAME, metadata_block

    env = gymnasium.make(ENV_ID).unwrapped
    n, nu = len(pol.mean), env.info.nu
    f32 = np.float32
    inits = [numpy_helper.from_array(pol.mean.astype(f32), "obs_mean"),
             numpy_helper.from_array(pol.inv_std.astype(f32), "obs_inv_std"),
             numpy_helper.from_array(np.array(-OBS_CLIP, f32), "obs_lo"), numpy_helper.from_array(np.array(OBS_CLIP, f32), "obs_hi"),
             numpy_helper.from_array(np.array(-1.0, f32), "act_lo"), numpy_helper.from_array(np.array(1.0, f32), "act_hi")]
    nodes = [helper.make_node("Sub", [INPUT_NAME, "obs_mean"], ["c"]), helper.make_node("Mul", ["c", "obs_inv_std"], ["z"]),
             helper.make_node("Clip", ["z", "obs_lo", "obs_hi"], ["h0"])]
    layers = list(zip(pol.mlp.coefs_, pol.mlp.intercepts_))
    for i, (w, b) in enumerate(layers):
        inits += [numpy_helper.from_array(w.astype(f32), f"w{i}"), numpy_helper.from_array(b.astype(f32), f"b{i}")]
        nodes += [helper.make_node("MatMul", [f"h{i}", f"w{i}"], [f"m{i}"]), helper.make_node("Add", [f"m{i}", f"b{i}"], [f"a{i}"])]
        if i < len(layers) - 1:
            nodes.append(helper.make_node("Tanh", [f"a{i}"], [f"h{i + 1}"]))
    nodes.append(helper.make_node("Clip", [f"a{len(layers) - 1}", "act_lo", "act_hi"], [OUTPUT_NAME]))
    graph = helper.make_graph(nodes, "balance2d_cloned", [helper.make_tensor_value_info(INPUT_NAME, TensorProto.FLOAT, ["batch", n])],
                              [helper.make_tensor_value_info(OUTPUT_NAME, TensorProto.FLOAT, ["batch", nu])], inits)
    m = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)], producer_name="stuntman examples/policy-balance/clone.py")
    m.ir_version = 8
    for k, v in metadata_block(env.info, SKILL, env.action_spec, provenance).items():
        p = m.metadata_props.add()
        p.key, p.value = k, v
    onnx.checker.check_model(m)
    out.parent.mkdir(parents=True, exist_ok=True)
    onnx.save(m, str(out))
    x = (np.random.default_rng(0).normal(size=(16, n)) / pol.inv_std + pol.mean).astype(f32)
    got = ort.InferenceSession(str(out), providers=["CPUExecutionProvider"]).run(None, {INPUT_NAME: x})[0]
    want = np.clip(pol.mlp.predict(pol.norm(x.astype(np.float64))), -1, 1)
    if not np.allclose(got, want, atol=1e-4):
        raise RuntimeError(f"exported policy differs from the fitted one (max {np.max(np.abs(got - want)):.2e})")
    return out


def _commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              cwd=Path(__file__).parent, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("runs/policy-balance-clone"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--imitate-steps", type=int, default=IMITATE_STEPS, help="ticks of balance acting")
    ap.add_argument("--dagger-rounds", type=int, default=DAGGER_ROUNDS)
    ap.add_argument("--dagger-steps", type=int, default=DAGGER_STEPS, help="labelled ticks per DAgger round")
    ap.add_argument("--vary", action=argparse.BooleanOptionalAction, default=True,
                    help="draw each episode's body and floor from evaluate --vary's distribution (default on)")
    args = ap.parse_args()
    import sklearn

    from stuntman.learn.variation import BodyFloorDistribution

    t0 = time.time()
    args.out.mkdir(parents=True, exist_ok=True)
    obs, acts, rews, ends = imitation_data(args.imitate_steps, args.seed, vary=args.vary)
    pol, mse = fit(obs, acts, args.seed)
    print(f"cloned: {len(obs)} ticks, MSE {mse:.5f}, {time.time() - t0:.0f} s", flush=True)
    rounds = []
    for k in range(args.dagger_rounds):
        o, a, r, e = imitation_data(args.dagger_steps, args.seed + 1 + k, pol, args.vary)
        obs, acts = np.concatenate([obs, o]), np.concatenate([acts, a])
        pol, mse = fit(obs, acts, args.seed + 1 + k)
        rounds.append({"labelled_ticks": len(obs), "student_episode_ends": int(e.sum()), "mse": round(mse, 6)})
        print(f"DAgger round {k + 1}: {len(obs)} labelled ticks, student episodes ended {int(e.sum())}x, "
              f"MSE {mse:.5f}, {time.time() - t0:.0f} s", flush=True)
    np.savez(args.out / "imitation.npz", obs=obs, acts=acts)
    prov = {"library": f"scikit-learn {sklearn.__version__} MLPRegressor", "seed": args.seed,
            "algorithm": f"behaviour cloning + {args.dagger_rounds} DAgger rounds (teacher: balance)",
            "steps": 0, "command": " ".join(["python", "examples/policy-balance/clone.py", *sys.argv[1:]]),
            "commit": _commit(), "env": ENV_ID,
            "bodies": ("drawn per episode: " + BodyFloorDistribution().describe()) if args.vary
            else "default body and floor",
            "behaviour_cloning": {"steps": int(len(obs)), "teacher": "balance", "imitate_steps": args.imitate_steps,
                                  "dagger_rounds": args.dagger_rounds, "dagger_steps_per_round": args.dagger_steps,
                                  "actor_mse": round(mse, 6), "rounds": rounds},
            "hyperparameters": {"hidden": list(HIDDEN), **MLP_KWARGS, "obs_var_floor": OBS_VAR_FLOOR, "obs_clip": OBS_CLIP},
            "wall_time_s": round(time.time() - t0, 1),
            "machine": f"{platform.machine()} {os.cpu_count()} cpus, OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS')}",
            "versions": {"numpy": np.__version__, "scikit-learn": sklearn.__version__,
                         "python": platform.python_version()}}
    path = to_onnx(pol, args.out / "balance2d.onnx", prov)
    (args.out / "training.json").write_text(json.dumps(prov, indent=2) + "\n")
    print(f"policy file {path} ({path.stat().st_size} bytes), {time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
