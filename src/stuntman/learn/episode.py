"""One perturbed episode of a controller (paper section 4.2.2), the unit of evaluation and sampling.

1. The character starts in the controller's nominal start state (``Controller.nominal_start``).
2. The perturbation process runs for ``bounds.duration_s``: a force of random magnitude in
   [0, ``force_max_n``] and random horizontal direction (forward or back for the planar character) on the
   pelvis (a declared, logged perturbation), while the PD servos drive the joints toward the start pose
   plus random target offsets in [-``target_offset_rad``, +``target_offset_rad``].
3. The state is handed to the controller under test, which runs until its post-conditions hold
   (label +1), its expected performance fails (label -1) or ``eval_horizon_s`` passes (label -1).
The episode stops as soon as its label is known. Only joint torques within the strength table and the
declared push act on the body; the audit of the episode is returned with it. Every tick is the one control
tick of ``stuntman.sim.loop.Stepper`` (one chunk of ``PHYSICS_STEPS_PER_TICK`` steps; the controller under
test, or the perturbation process's hold, drives ``c0``; bystanders run their own controller).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from stuntman.control.actuation import ActuatorBank
from stuntman.control.controller import Command, Controller, GainRow, gain_vectors
from stuntman.controllers import registry as creg
from stuntman.sim.audit import Audit
from stuntman.sim.constants import CONTROL_DT_S, PHYSICS_STEPS_PER_TICK
from stuntman.sim.features import features
from stuntman.sim.loop import Stepper
from stuntman.sim.perturb import PerturbationBounds, Perturbations, Push  # PerturbationBounds: re-exported
from stuntman.sim.sensors import SensorSuite
from stuntman.sim.world import GROUND_FRICTION, World

TIMESTEP_STEPS = PHYSICS_STEPS_PER_TICK  # physics steps per control tick (the name scripts import)
HOLD_GAINS = (GainRow("*", 4.0, 0.15),)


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
    # the COM's horizontal displacement from hand-over to the label (m), in the heading frame at hand-over:
    # (forward, left); what a locomotion objective scores (stuntman.tuning: speed and drift terms)
    travel_m: tuple[float, float] = (0.0, 0.0)
    # the evaluated character's body and the floor (what ``--vary`` draws; the defaults otherwise)
    height_m: float = math.nan
    mass_kg: float = math.nan
    sex: str = ""
    friction: float = math.nan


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


class PerturbedStart:
    """An episode after the perturbation process, at the moment of hand-over (its ``features`` are known;
    ``finish()`` runs the controller). Lets active sampling look at many starts and finish only some."""

    def __init__(self, controller: str, kind: str, rng: np.random.Generator, bounds: PerturbationBounds,
                 variant: str | None = None, params=None, body: dict | None = None,
                 floor_friction: float | None = None, torque_velocity: bool | None = None,
                 floor_contact: str | None = None):
        self.controller, self.kind = controller, kind
        self.params = params  # the controller's params (None: its params file or defaults)
        self.cls = cls = creg.get_class(controller, kind)
        self.spec = spec = start_spec(cls, kind, variant)
        cfg = dataclasses.replace(spec.character, name="c0", **(body or {}))  # body: CharacterConfig keywords
        others = [dataclasses.replace(o, name=f"other{i}") for i, o in enumerate(spec.others)]
        if torque_velocity is not None:  # the human limits (None: each kind's default), for every character
            cfg = dataclasses.replace(cfg, torque_velocity=bool(torque_velocity))
            others = [dataclasses.replace(o, torque_velocity=bool(torque_velocity)) for o in others]
        friction = GROUND_FRICTION if floor_friction is None else floor_friction
        self.world = world = World([cfg] + others, spec.props, friction, floor_contact)
        world.reset(rng)
        self.m, self.d = world.model, world.data
        self.ch = ch = world.characters[0]
        self.suite = SensorSuite(world)
        self.bank = ActuatorBank(self.m, self.d, ch)
        # bystanders (e.g. a tackle's target): each runs spec.others_controller throughout
        self.others = [(ActuatorBank(self.m, self.d, c), creg.make(spec.others_controller, c.info))
                       for c in world.characters[1:]]
        self.perturb = Perturbations(world)
        offsets = rng.uniform(-bounds.target_offset_rad, bounds.target_offset_rad, size=ch.nu)
        hold = HoldPose(ch.info, spec.hold_pose or cfg.pose, offsets)
        self.magnitude = float(rng.uniform(0.0, bounds.force_max_n))
        self.direction = float(rng.choice([0.0, 180.0])) if ch.info.planar else float(rng.uniform(-180.0, 180.0))
        s = self.suite.update()[0]
        if self.magnitude > 0 and spec.lead_in is None:
            self.perturb.add_push(Push("c0", 0.0, self.magnitude, self.direction, bounds.duration_s), s.heading)
        self.audit = Audit(world)
        self.stepper = Stepper(world, self.perturb, self.audit,
                               [self.bank] + [bank for bank, _ in self.others])
        self._bystanders = [ctrl.step for _, ctrl in self.others]
        self.unstable = ""
        try:
            if spec.lead_in is not None:
                self._lead_in(spec.lead_in, bounds)
            else:
                for _ in range(int(round(bounds.duration_s / CONTROL_DT_S))):  # the sensors are current here
                    self._tick(hold)
                    self.suite.update()
        except FloatingPointError as e:
            self.unstable = str(e)
            self.suite.update()
        self.s = self.suite.sensors[0]
        self.features = features(self.s)

    def _lead_in(self, lead, bounds: PerturbationBounds) -> None:
        """``StartSpec.lead_in``: its controller drives ``c0`` from the initial state for ``lead.duration_s``
        (its commands delivered on time); the push starts ``bounds.duration_s`` before the end."""
        ctrl = creg.make(lead.controller, self.ch.info)
        ctrl.goal = lead.goal
        s = self.suite.sensors[0]
        ctrl.on_activate(s)
        t0 = s.t
        commands = sorted(lead.commands)
        n = int(round(lead.duration_s / CONTROL_DT_S))
        n_push = n - int(round(bounds.duration_s / CONTROL_DT_S))
        for i in range(n):
            if i == n_push and self.magnitude > 0:
                self.perturb.add_push(Push("c0", s.t, self.magnitude, self.direction, bounds.duration_s), s.heading)
            while commands and s.t - t0 >= commands[0][0] - 1e-9:
                _, word, args = commands.pop(0)
                ctrl.on_command(word, tuple(args))
            ctrl.pre_tick(s, s.t - t0)
            self._tick(ctrl)
            s = self.suite.update()[0]

    def _tick(self, cmd_source) -> None:
        """One control tick with ``cmd_source.step`` driving ``c0`` on the sensors as last updated (the
        caller updates them after the tick); FloatingPointError if the simulation went unstable."""
        if not self.stepper.tick([cmd_source.step, *self._bystanders], self.suite.sensors):
            raise FloatingPointError(self.audit.unstable_reason)

    def finish(self, on_tick=None) -> Episode:
        """Run the controller from the hand-over until its label; ``on_tick(ctrl, s)``, if given, sees every
        control step (``run_until_labelled``: probes keep their statistics there)."""
        s, spec, cls = self.s, self.spec, self.cls
        t0 = s.t
        h0, x0, y0 = s.heading, float(s.com[0]), float(s.com[1])  # the sensors update in place: copy them
        label, reason, pre_held = -1, f"unstable: {self.unstable}", False
        if not self.unstable:
            try:
                ctrl = creg.make(self.controller, self.ch.info, params=self.params)
                if spec.goal is not None:
                    ctrl.goal = spec.goal
                pre_held = ctrl.preconditions(s, spec.goal) > 0
                ctrl.on_activate(s)
                label, reason = run_until_labelled(ctrl, s, self._tick, lambda: self.suite.update()[0],
                                                   cls.eval_horizon_s, on_tick)
            except FloatingPointError as e:
                label, reason = -1, f"unstable: {e}"
        info = self.ch.info
        end = self.suite.sensors[0]
        ex, ey = float(end.com[0]) - x0, float(end.com[1]) - y0
        c, sn = math.cos(h0), math.sin(h0)
        return Episode(self.controller, self.kind, label, reason, t0, float(self.d.time), self.features,
                       self.magnitude, self.direction, bool(self.audit.report()["clean"]), bool(pre_held),
                       (c * ex + sn * ey, -sn * ex + c * ey), info.height_m, info.mass_kg, info.sex,
                       self.world.floor_friction)


def run_until_labelled(ctrl: Controller, s, tick, update, horizon: float, on_tick=None) -> tuple[int, str]:
    """Run an activated controller from sensors ``s`` until its label is known: +1 when its post-conditions
    hold, -1 when its expected performance fails or ``horizon`` seconds pass. ``tick(ctrl)`` advances the
    simulation one control step, ``update()`` returns the new sensors; ``on_tick(ctrl, s)``, if given, sees
    every control step (optimisation scripts keep their own statistics there)."""
    t0 = s.t
    while True:
        elapsed = s.t - t0
        ctrl.pre_tick(s, elapsed)
        if on_tick is not None:
            on_tick(ctrl, s)
        if not ctrl.expected_performance(s, elapsed):
            return -1, ctrl.why_failed(s, elapsed)
        if ctrl.postconditions(s):
            return 1, "post-conditions hold"
        if elapsed >= horizon:
            return -1, f"post-conditions not reached within {horizon:g} s"
        tick(ctrl)
        s = update()


def run_episode(controller: str, kind: str, rng: np.random.Generator,
                bounds: PerturbationBounds = PerturbationBounds(), variant: str | None = None,
                params=None, body: dict | None = None, floor_friction: float | None = None,
                torque_velocity: bool | None = None, floor_contact: str | None = None) -> Episode:
    """One episode; ``params`` (a params dataclass or mapping) for the controller under test, if given;
    ``body`` (CharacterConfig keywords) and ``floor_friction`` for the evaluated character and the floor;
    ``torque_velocity`` and ``floor_contact`` the human limits (``characters.torque_velocity``,
    ``sim.world.FLOOR_CONTACTS``; None: the kinds' defaults)."""
    return PerturbedStart(controller, kind, rng, bounds, variant, params=params, body=body,
                          floor_friction=floor_friction, torque_velocity=torque_velocity,
                          floor_contact=floor_contact).finish()


def run_stream_episode(controller: str, kind: str, ss: np.random.SeedSequence,
                       bounds: PerturbationBounds = PerturbationBounds(), variant: str | None = None,
                       body: dict | None = None, vary=None, torque_velocity: bool | None = None,
                       floor_contact: str | None = None) -> Episode:
    """The episode of seed sequence ``ss``. With ``vary`` (a ``learn.variation.BodyFloorDistribution``)
    the evaluated character's body and the floor friction are drawn from ``ss``'s body stream
    (``variation.body_stream``) and replace ``body``; the perturbation draws are the same either way."""
    friction = None
    if vary is not None:
        bf = vary.sample_for(ss)
        body, friction = bf.character_kwargs(), bf.friction
    return run_episode(controller, kind, np.random.default_rng(ss), bounds, variant, body=body, floor_friction=friction,
                       torque_velocity=torque_velocity, floor_contact=floor_contact)


def evaluate(controller: str, kind: str, trials: int = 20, seed: int = 0,
             bounds: PerturbationBounds = PerturbationBounds(), variant: str | None = None,
             body: dict | None = None, vary=None, torque_velocity: bool | None = None,
             floor_contact: str | None = None) -> list[Episode]:
    """``trials`` independent episodes; trial i uses ``SeedSequence(seed).spawn`` stream i. ``body``:
    ``CharacterConfig`` keywords (``height_m``, ``mass_kg``, ``sex``) for the evaluated character;
    ``vary``: a body-and-floor distribution drawn from per trial instead (see ``run_stream_episode``);
    ``torque_velocity``, ``floor_contact``: the human limits (see ``run_episode``)."""
    streams = np.random.SeedSequence(seed).spawn(trials)
    return [run_stream_episode(controller, kind, ss, bounds, variant, body, vary, torque_velocity, floor_contact)
            for ss in streams]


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
