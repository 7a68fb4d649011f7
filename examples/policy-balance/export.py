"""Export a trained stable-baselines3 PPO policy to a stuntman policy file (ONNX with a metadata block).

    python examples/policy-balance/export.py runs/policy-balance --out balance2d.onnx

The ONNX graph is: observation normalisation (VecNormalize's running mean and variance, clipped like in
training) -> the policy MLP -> the action mean (the deterministic action). The metadata block
(``stuntman.controllers.learned.policy_file``) records the character, the observation and action specs and the training
provenance. Needs the ``[rl]`` extra.
"""

from __future__ import annotations

import argparse
import json
import pickle  # noqa: S403 - only to read our own VecNormalize statistics during export, never by stuntman
from pathlib import Path

import numpy as np
import onnx
import torch

from stuntman.controllers.learned.policy_file import INPUT_NAME, OUTPUT_NAME, metadata_block
from stuntman.sim.world import CharacterConfig, World

KIND = "terminator2d"
SKILL = "balance"
ENV_ID = "stuntman/Balance2D-v0"


class _Deterministic(torch.nn.Module):
    def __init__(self, policy, mean: np.ndarray, var: np.ndarray, clip: float, eps: float):
        super().__init__()
        self.policy = policy
        self.register_buffer("mean", torch.as_tensor(mean, dtype=torch.float32))
        self.register_buffer("inv_std", torch.as_tensor(1.0 / np.sqrt(var + eps), dtype=torch.float32))
        self.clip = float(clip)

    def forward(self, obs):
        x = torch.clamp((obs - self.mean) * self.inv_std, -self.clip, self.clip)
        latent_pi, _ = self.policy.mlp_extractor(self.policy.extract_features(x, self.policy.pi_features_extractor))
        return torch.clamp(self.policy.action_net(latent_pi), -1.0, 1.0)


def export(model_zip: Path, vecnorm_pkl: Path, out: Path, provenance: dict) -> Path:
    from stable_baselines3 import PPO

    import stuntman.envs  # noqa: F401
    import gymnasium

    model = PPO.load(model_zip, device="cpu")
    with open(vecnorm_pkl, "rb") as f:
        vn = pickle.load(f)  # noqa: S301 - our own training output
    env = gymnasium.make(ENV_ID).unwrapped
    net = _Deterministic(model.policy, vn.obs_rms.mean, vn.obs_rms.var, vn.clip_obs, vn.epsilon).eval()
    n = env.observation_space.shape[0]
    tmp = out.with_suffix(".tmp.onnx")
    torch.onnx.export(net, (torch.zeros(1, n),), str(tmp), input_names=[INPUT_NAME], output_names=[OUTPUT_NAME],
                      dynamic_axes={INPUT_NAME: {0: "batch"}, OUTPUT_NAME: {0: "batch"}}, opset_version=17,
                      dynamo=False)
    m = onnx.load(str(tmp))
    info = World([CharacterConfig(KIND)]).characters[0].info
    provenance = dict(provenance, exported_from="stable-baselines3 PPO MlpPolicy (deterministic action mean)")
    bc = provenance.get("behaviour_cloning") or {}
    if bc.get("steps"):  # say what actually trained it
        stages = [f"behaviour cloning + {bc.get('dagger_rounds', 0)} DAgger rounds (teacher: {bc.get('teacher')})"]
        if provenance.get("steps"):
            stages.append(f"PPO ({provenance['steps']} steps)")
        provenance["algorithm"] = "; then ".join(stages)
    for k, v in metadata_block(info, SKILL, env.action_spec, provenance).items():
        p = m.metadata_props.add()
        p.key, p.value = k, v
    m.producer_name = "stuntman examples/policy-balance/export.py"
    onnx.checker.check_model(m)
    onnx.save(m, str(out))
    tmp.unlink()
    # the exported graph computes what the trained policy computes
    x = (np.random.default_rng(0).normal(size=(8, n)) * np.sqrt(vn.obs_rms.var) + vn.obs_rms.mean).astype(np.float32)
    import onnxruntime as ort

    got = ort.InferenceSession(str(out), providers=["CPUExecutionProvider"]).run(None, {INPUT_NAME: x})[0]
    want, _ = model.predict(vn.normalize_obs(x), deterministic=True)
    if not np.allclose(got, np.clip(want, -1, 1), atol=1e-4):
        raise RuntimeError(f"exported policy differs from the trained one (max {np.max(np.abs(got - want)):.2e})")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", type=Path, help="training output directory (ppo.zip, vecnormalize.pkl, training.json)")
    ap.add_argument("--out", type=Path, default=None, help="policy file (default: RUN/balance2d.onnx)")
    ap.add_argument("--prefix", default="", help="checkpoint prefix, e.g. 'cloned-' for the imitation stage")
    args = ap.parse_args()
    r, p = args.run, args.prefix
    prov = json.loads((r / f"{p}training.json").read_text())
    path = export(r / f"{p}ppo.zip", r / f"{p}vecnormalize.pkl", args.out or r / "balance2d.onnx", prov)
    print(f"wrote {path} ({path.stat().st_size} bytes)")


if __name__ == "__main__":
    main()
