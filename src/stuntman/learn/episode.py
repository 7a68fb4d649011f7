"""One perturbed episode of a controller (paper section 4.2.2), the unit of evaluation and sampling.

1. The character starts in the controller's nominal start state (``Controller.nominal_start``).
2. The perturbation process runs for ``bounds.duration_s``: a force of random magnitude in
   [0, ``force_max_n``] and random horizontal direction (forward or back for the planar character) on the
   pelvis (a declared, logged perturbation), while the PD servos drive the joints toward the start pose
   plus random target offsets in [-``target_offset_rad``, +``target_offset_rad``].
3. The state is handed to the controller under test, which runs until its post-conditions hold
   (label +1), its expected performance fails (label -1) or ``eval_horizon_s`` passes (label -1).
The episode stops as soon as its label is known. Only joint torques within the strength table and the
declared push act on the body; the audit of the episode is returned with it.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from stuntman.control.actuation import ActuatorBank
from stuntman.control.controller import Command, Controller, GainRow, gain_vectors
from stuntman.controllers import registry as creg
from stuntman.learn.features import features
from stuntman.sim.audit import Audit
from stuntman.sim.perturb import Perturbations, Push
from stuntman.sim.sensors import SensorSuite
from stuntman.sim.world import World

CONTROL_DT_S = 0.02
TIMESTEP_STEPS = 10  # physics steps per control tick (2 ms each)
HOLD_GAINS = (GainRow("*", 4.0, 0.15),)


@dataclasses.dataclass(frozen=True)
class PerturbationBounds:
    """Bounds of the paper's perturbation process. Defaults are the 'small perturbations' of evaluate."""

    force_max_n: float = 40.0
    duration_s: float = 0.3
    target_offset_rad: float = 0.03


@dataclasses.dataclass
class Episode:
    controller: str
    kind: str
    label: int  # +1 success, -1 failure
    reason: str
    t_handover: float
    t_end: float
    features: np.ndarray
    push_n: float
    push_dir_deg: float
    audit_clean: bool
    pre_held: bool  # the controller's hand-written pre-conditions held at hand-over


class HoldPose(Controller):
    """The perturbation process's controller: PD toward a pose plus fixed random offsets."""

    name = "perturbation-hold"
    weight = 1

    def __init__(self, info, pose: str, offsets: np.ndarray):
        super().__init__(info)
        kp, kv = gain_vectors(info, HOLD_GAINS)
        target = np.clip(info.pose_vector(pose) + offsets, info.range_rad[:, 0], info.range_rad[:, 1])
        self._cmd = Command("pd", target, kp, kv)

    def step(self, s) -> Command:
        return self._cmd


def start_spec(cls, kind: str, variant: str | None = None):
    """The controller's nominal start, or one of its named start variants."""
    if variant is None:
        return cls.nominal_start(kind)
    variants = cls.start_variants(kind)
    if variant not in variants:
        raise KeyError(f"controller {cls.name!r} has no start variant {variant!r}; valid: "
                       f"{', '.join(variants) or 'none'}")
    return variants[variant]


def run_episode(controller: str, kind: str, rng: np.random.Generator,
                bounds: PerturbationBounds = PerturbationBounds(), variant: str | None = None) -> Episode:
    cls = creg.get_class(controller, kind)
    spec = start_spec(cls, kind, variant)
    cfg = dataclasses.replace(spec.character, name="c0")
    world = World([cfg], spec.props)
    world.reset(rng)
    m, d = world.model, world.data
    ch = world.characters[0]
    suite = SensorSuite(world)
    bank = ActuatorBank(m, d, ch)
    perturb = Perturbations(world)
    offsets = rng.uniform(-bounds.target_offset_rad, bounds.target_offset_rad, size=ch.nu)
    hold = HoldPose(ch.info, spec.hold_pose or cfg.pose, offsets)
    magnitude = float(rng.uniform(0.0, bounds.force_max_n))
    direction = float(rng.choice([0.0, 180.0])) if ch.info.planar else float(rng.uniform(-180.0, 180.0))
    s = suite.update()[0]
    if magnitude > 0:
        perturb.add_push(Push("c0", 0.0, magnitude, direction, bounds.duration_s), s.heading)
    audit = Audit(world)

    def tick(cmd_source) -> None:
        perturb.apply(float(d.time))
        bank.apply(cmd_source.step(suite.sensors[0]))
        audit.before_step(perturb.expected)
        mujoco.mj_step(m, d, TIMESTEP_STEPS)
        if not audit.after_step():
            raise FloatingPointError(audit.unstable_reason)

    label, reason = -1, ""
    try:
        n_hold = int(round(bounds.duration_s / CONTROL_DT_S))
        for _ in range(n_hold):
            suite.update()
            tick(hold)
        s = suite.update()[0]
        t0 = s.t
        feats = features(s)
        ctrl = creg.make(controller, ch.info)
        if spec.goal is not None:
            ctrl.goal = spec.goal
        pre_held = ctrl.preconditions(s, spec.goal) > 0
        ctrl.on_activate(s)
        horizon = cls.eval_horizon_s
        while True:
            elapsed = s.t - t0
            ctrl.pre_tick(s, elapsed)
            if not ctrl.expected_performance(s, elapsed):
                label, reason = -1, ctrl.why_failed(s, elapsed)
                break
            if ctrl.postconditions(s):
                label, reason = 1, "post-conditions hold"
                break
            if elapsed >= horizon:
                label, reason = -1, f"post-conditions not reached within {horizon:g} s"
                break
            tick(ctrl)
            s = suite.update()[0]
    except FloatingPointError as e:
        label, reason = -1, f"unstable: {e}"
        feats = features(suite.sensors[0])
        t0 = float(d.time)
        pre_held = False
    return Episode(controller, kind, label, reason, t0, float(d.time), feats, magnitude, direction,
                   bool(audit.report()["clean"]), bool(pre_held))


def evaluate(controller: str, kind: str, trials: int = 20, seed: int = 0,
             bounds: PerturbationBounds = PerturbationBounds(), variant: str | None = None) -> list[Episode]:
    """``trials`` independent episodes; trial i uses ``SeedSequence(seed).spawn`` stream i."""
    streams = np.random.SeedSequence(seed).spawn(trials)
    return [run_episode(controller, kind, np.random.default_rng(ss), bounds, variant) for ss in streams]


def summarize(episodes: list[Episode]) -> dict:
    n = len(episodes)
    ok = sum(e.label > 0 for e in episodes)
    reasons: dict[str, int] = {}
    for e in episodes:
        if e.label < 0:
            reasons[e.reason] = reasons.get(e.reason, 0) + 1
    applicable = [e for e in episodes if e.pre_held]
    ok_app = sum(e.label > 0 for e in applicable)
    return {"trials": n, "successes": ok, "rate": ok / n if n else math.nan,
            "applicable": len(applicable),
            "rate_when_pre_held": ok_app / len(applicable) if applicable else math.nan,
            "failures": dict(sorted(reasons.items(), key=lambda kv: -kv[1])),
            "audit_clean": all(e.audit_clean for e in episodes),
            "mean_time_s": float(np.mean([e.t_end - e.t_handover for e in episodes])) if n else math.nan}
