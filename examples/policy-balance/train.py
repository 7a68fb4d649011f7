"""Train a balance-under-pushes policy for the planar character with PPO (stable-baselines3), on CPU.

    OMP_NUM_THREADS=1 python examples/policy-balance/train.py --minutes 40 --out runs/policy-balance

Two stages, both in ``stuntman/Balance2D-v0`` (its reset distribution and pushes; each episode's body and
floor drawn from ``evaluate --vary``'s distribution unless ``--no-vary``; the teacher data come from
``imitation.py``, shared with the torch-free ``clone.py``):

1. Behaviour cloning (``--imitate-steps``, default 30000; 0 skips it): the hand-written ``balance``
   controller acts in the environment, its servo targets are recorded as actions of the environment's
   action spec, and the PPO actor's mean is fitted to them (mean squared error); the observation
   normalisation starts from the recorded observations. A pure-PPO run from scratch (``--imitate-steps 0``)
   learned too slowly on a shared 2-core machine (about 180 steps/s: after 86k steps its episodes were as
   short as those of the untrained policy).
2. PPO from that start, for the rest of the ``--minutes`` budget.

Writes ``<out>/ppo.zip`` and ``<out>/vecnormalize.pkl`` (stable-baselines3's own checkpoint formats, for
resuming this training only; stuntman never loads them) every ``--checkpoint-min`` minutes and at the end,
then the policy file ``<out>/balance2d.onnx`` (``export.py``), which is what the pool uses. Needs the
``[rl]`` extra: ``pip install -e '.[rl]'``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import torch  # noqa: E402
from stable_baselines3 import PPO  # noqa: E402
from stable_baselines3.common.callbacks import BaseCallback  # noqa: E402
from stable_baselines3.common.env_util import make_vec_env  # noqa: E402
from stable_baselines3.common.vec_env import VecNormalize  # noqa: E402

import stuntman.envs  # noqa: E402,F401 - registers the environments
from stuntman.learn.variation import BodyFloorDistribution  # noqa: E402
from clone import _commit  # noqa: E402 - beside this script
from imitation import imitation_data  # noqa: E402 - beside this script (torch-free, shared with clone.py)

ENV_ID = "stuntman/Balance2D-v0"
# PPO settings (stable-baselines3 defaults except where noted)
N_ENVS = 4
PPO_KWARGS = dict(n_steps=1024, batch_size=256, n_epochs=5, learning_rate=5e-5, gamma=0.99, gae_lambda=0.95,
                  clip_range=0.2, ent_coef=0.0, policy_kwargs=dict(net_arch=[64, 64], log_std_init=-2.0))
BC_ITERATIONS = 3000
DAGGER_ROUNDS = 3  # after cloning the teacher's own rollouts: rounds of student rollouts labelled by the teacher
DAGGER_STEPS = 10_000  # ticks per round
OBS_VAR_FLOOR = 1e-4  # added to the observation variance: near-constant features are not blown up
BC_BATCH = 256
BC_LR = 1e-3


def student_of(model, venv):
    """The actor's deterministic action for a raw observation (normalised as in training)."""
    pol = model.policy

    def act(o: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            x = torch.as_tensor(venv.normalize_obs(o[None]), dtype=torch.float32)
            lat = pol.mlp_extractor.forward_actor(pol.extract_features(x, pol.pi_features_extractor))
            return np.clip(pol.action_net(lat)[0].numpy(), -1.0, 1.0)
    return act


def clone(model, venv, obs: np.ndarray, acts: np.ndarray, rews: np.ndarray, ends: np.ndarray,
          seed: int, set_norm: bool = True) -> tuple[float, float]:
    """Fit the actor's mean to ``acts`` (behaviour cloning) and the critic to the teacher's normalised
    discounted returns (so PPO's first advantages are meaningful and do not undo the cloned actor);
    starts the observation and reward normalisation from the teacher's data. Returns both final MSEs."""
    gamma = PPO_KWARGS["gamma"]
    if set_norm:
        venv.obs_rms.mean = obs.mean(axis=0).astype(np.float64)
        venv.obs_rms.var = obs.var(axis=0).astype(np.float64) + OBS_VAR_FLOOR
        venv.obs_rms.count = float(len(obs))
    running, acc = np.zeros(len(rews)), 0.0  # VecNormalize's return statistic: the running discounted sum
    for i, r in enumerate(rews):
        acc = acc * gamma + r
        running[i] = acc
        if ends[i]:
            acc = 0.0
    venv.ret_rms.mean, venv.ret_rms.var, venv.ret_rms.count = float(running.mean()), float(running.var()), float(len(rews))
    scale = 1.0 / np.sqrt(venv.ret_rms.var + venv.epsilon)
    togo, acc = np.zeros(len(rews)), 0.0
    for i in range(len(rews) - 1, -1, -1):
        acc = rews[i] * scale + (0.0 if ends[i] else gamma * acc)
        togo[i] = acc
    x = torch.as_tensor(venv.normalize_obs(obs), dtype=torch.float32)
    y = torch.as_tensor(acts, dtype=torch.float32)
    v = torch.as_tensor(togo, dtype=torch.float32)
    pol = model.policy
    opt = torch.optim.Adam(pol.parameters(), lr=BC_LR)
    g = torch.Generator().manual_seed(seed)
    loss_pi = loss_v = torch.tensor(float("nan"))
    for _ in range(BC_ITERATIONS):
        idx = torch.randint(0, len(x), (BC_BATCH,), generator=g)
        feats = pol.extract_features(x[idx], pol.pi_features_extractor)
        latent_pi, latent_vf = pol.mlp_extractor(feats)
        loss_pi = torch.mean((pol.action_net(latent_pi) - y[idx]) ** 2)
        loss_v = torch.mean((pol.value_net(latent_vf).squeeze(-1) - v[idx]) ** 2)
        opt.zero_grad()
        (loss_pi + loss_v).backward()
        opt.step()
    with torch.no_grad():  # keep the exploration noise where it was initialised
        pol.log_std.fill_(PPO_KWARGS["policy_kwargs"]["log_std_init"])
    return float(loss_pi), float(loss_v)


class WallClock(BaseCallback):
    """Stops training after ``minutes`` of wall time; checkpoints every ``every_min`` minutes."""

    def __init__(self, minutes: float, every_min: float, save):
        super().__init__()
        self.deadline = time.time() + 60.0 * minutes
        self.every = 60.0 * every_min
        self.next_save = time.time() + self.every
        self.save = save

    def _on_step(self) -> bool:
        now = time.time()
        if now >= self.next_save:
            self.next_save = now + self.every
            self.save()
        return now < self.deadline


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=40.0, help="wall-clock training budget")
    ap.add_argument("--steps", type=int, default=20_000_000, help="upper bound on environment steps")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("runs/policy-balance"))
    ap.add_argument("--checkpoint-min", type=float, default=5.0)
    ap.add_argument("--dagger-rounds", type=int, default=DAGGER_ROUNDS)
    ap.add_argument("--dagger-steps", type=int, default=DAGGER_STEPS, help="labelled ticks per DAgger round")
    ap.add_argument("--vary", action=argparse.BooleanOptionalAction, default=True,
                    help="draw each episode's body and floor from evaluate --vary's distribution (default on)")
    ap.add_argument("--ppo", action=argparse.BooleanOptionalAction, default=True,
                    help="fine-tune the cloned policy with PPO for the rest of --minutes (--no-ppo: export "
                         "the cloned policy)")
    ap.add_argument("--imitate-steps", type=int, default=30_000,
                    help="behaviour-cloning ticks of the hand-written balance before PPO (0: none)")
    args = ap.parse_args()
    torch.set_num_threads(1)
    args.out.mkdir(parents=True, exist_ok=True)
    venv = VecNormalize(make_vec_env(ENV_ID, n_envs=N_ENVS, seed=args.seed, env_kwargs={"vary": args.vary}),
                        norm_obs=True, norm_reward=True,
                        clip_obs=10.0, gamma=PPO_KWARGS["gamma"])
    model = PPO("MlpPolicy", venv, seed=args.seed, verbose=1, device="cpu", **PPO_KWARGS)
    t0 = time.time()

    def save():
        model.save(args.out / "ppo.zip")
        venv.save(str(args.out / "vecnormalize.pkl"))
        (args.out / "training.json").write_text(json.dumps(provenance(), indent=2) + "\n")

    def provenance() -> dict:
        import stable_baselines3

        return {"library": f"stable-baselines3 {stable_baselines3.__version__}", "algorithm": "PPO",
                "behaviour_cloning": bc,
                "steps": int(model.num_timesteps), "seed": args.seed, "wall_time_s": round(time.time() - t0, 1),
                "machine": f"{platform.machine()} {platform.processor() or ''} {os.cpu_count()} cpus, "
                           f"torch threads {torch.get_num_threads()}".strip(),
                "command": " ".join(["python", "examples/policy-balance/train.py", *sys.argv[1:]]),
                "commit": _commit(),
                "env": ENV_ID, "n_envs": N_ENVS,
                "bodies": ("drawn per episode: " + BodyFloorDistribution().describe()) if args.vary
                else "default body and floor",
                "hyperparameters": {k: v for k, v in PPO_KWARGS.items() if k != "policy_kwargs"}
                | {"net_arch": PPO_KWARGS["policy_kwargs"]["net_arch"],
                   "log_std_init": PPO_KWARGS["policy_kwargs"]["log_std_init"]},
                "versions": {"torch": torch.__version__, "numpy": np.__version__,
                             "python": platform.python_version()}}

    bc = {"steps": 0}
    if args.imitate_steps > 0:
        cache = args.out / "imitation.npz"
        if cache.is_file():
            d = np.load(cache)
            obs, acts, rews, ends = d["obs"], d["acts"], d["rews"], d["ends"]
        else:
            obs, acts, rews, ends = imitation_data(args.imitate_steps, args.seed, vary=args.vary)
            np.savez(cache, obs=obs, acts=acts, rews=rews, ends=ends)
        mse, vmse = clone(model, venv, obs, acts, rews, ends, args.seed)
        for k in range(args.dagger_rounds):  # DAgger: the teacher labels the states the student visits
            more = imitation_data(args.dagger_steps, args.seed + 1 + k, student_of(model, venv), args.vary)
            obs, acts, rews, ends = (np.concatenate([a, b]) for a, b in zip((obs, acts, rews, ends), more))
            mse, vmse = clone(model, venv, obs, acts, rews, ends, args.seed + 1 + k, set_norm=False)
            print(f"DAgger round {k + 1}: {len(obs)} labelled ticks, actor MSE {mse:.5f}, {time.time() - t0:.0f} s")
        bc = {"steps": len(obs), "teacher": "balance", "iterations": BC_ITERATIONS, "actor_mse": round(mse, 5),
              "dagger_rounds": args.dagger_rounds, "dagger_steps_per_round": args.dagger_steps,
              "critic_mse": round(vmse, 5), "wall_time_s": round(time.time() - t0, 1)}
        print(f"behaviour cloning: {len(obs)} ticks of balance, actor MSE {mse:.4f}, critic MSE {vmse:.4f}, "
              f"{time.time() - t0:.0f} s")
        save()  # the cloned policy, before any PPO update
        for f in ("ppo.zip", "vecnormalize.pkl", "training.json"):
            (args.out / f).replace(args.out / f"cloned-{f}")

    from export import export  # noqa: E402 - beside this script

    if not args.ppo:
        p = "cloned-" if args.imitate_steps > 0 else ""
        if not p:
            save()
        path = export(args.out / f"{p}ppo.zip", args.out / f"{p}vecnormalize.pkl", args.out / "balance2d.onnx",
                      json.loads((args.out / f"{p}training.json").read_text()))
        print(f"cloned policy (no PPO) in {time.time() - t0:.0f} s; policy file {path}")
        return
    model.learn(total_timesteps=args.steps, callback=WallClock(args.minutes - (time.time() - t0) / 60.0, args.checkpoint_min, save))
    save()
    path = export(args.out / "ppo.zip", args.out / "vecnormalize.pkl", args.out / "balance2d.onnx",
                  json.loads((args.out / "training.json").read_text()))
    print(f"trained {model.num_timesteps} steps in {time.time() - t0:.0f} s; policy file {path}")


if __name__ == "__main__":
    main()
