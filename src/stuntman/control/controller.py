"""The controller contract (paper section 3, Fig. 2).

A controller is a black box that answers four questions about the character, from the shared sensors:

``preconditions(s, goal) -> int``
    Suitability score. 0: unsuited to the current state. 1-10: can do something sensible. 10-20: can also
    guarantee reaching the goal. The default is the paper's scheme: ``weight`` if the pre-condition
    ``self.pre`` holds, else 0. Must be side-effect free and cheap (the supervisor polls it).
``postconditions(s) -> bool``
    True when the controller has succeeded (its target region ``self.post`` is reached). Judged from the
    physical state only, never from a timer or the controller's own bookkeeping. On success a
    ``sustaining`` controller keeps control and holds that state; a transition controller
    (``sustaining = False``) hands over.
``expected_performance(s, t) -> bool``
    False as soon as failure is detected; ``t`` is the time (s) since activation. Default: ``self.perf``
    holds and ``t`` is within ``time_budget_s``.
``step(s) -> Command``
    The action for this control tick: joint targets for the position servos (with gains), or joint
    torques. Either way the actuators clamp the torque to the character's strength table.
``on_activate(s)`` / ``on_deactivate(s)``
    Reset or tidy internal state (FSM phase, timers). Called by the supervisor.

A controller instance belongs to one character. Subclasses set ``name``, ``weight``, and the named
conditions ``pre``, ``post``, ``perf`` (``stuntman.control.conditions``), and implement ``step``.
"""

from __future__ import annotations

import abc
import dataclasses
from typing import ClassVar

import numpy as np

from stuntman.control.conditions import Always, Condition, Never
from stuntman.control.params import load_default
from stuntman.control.params import resolve as resolve_params


@dataclasses.dataclass
class Goal:
    """What the supervisor wants: the commanded controller name (if any) and its arguments."""

    command: str | None = None
    args: tuple[str, ...] = ()


@dataclasses.dataclass(frozen=True)
class LeadIn:
    """How a start state that no pose can give is reached honestly (a run starts from a walk at speed): the
    character, from its initial configuration, is driven by ``controller`` (activated with ``goal``) for
    ``duration_s``, which receives ``commands`` as (seconds after its activation, word, args); the
    perturbation process's push then acts over the lead-in's last ``PerturbationBounds.duration_s`` while
    that controller keeps driving (no servo target offsets: the lead-in controller holds no pose)."""

    controller: str
    duration_s: float
    goal: Goal | None = None
    commands: tuple[tuple[float, str, tuple[str, ...]], ...] = ()


@dataclasses.dataclass
class StartSpec:
    """A controller's nominal start: the character's initial configuration, the props it needs, the pose
    the PD servos hold while the perturbation process runs, and the goal (command) it is started with;
    ``lead_in`` (optional): a controller that drives the character there first (``LeadIn``)."""

    character: "object"  # stuntman.sim.world.CharacterConfig
    props: list = dataclasses.field(default_factory=list)  # stuntman.sim.world.PropConfig
    hold_pose: str | None = None  # default: the character's initial pose
    goal: Goal | None = None
    # other characters in the scene (e.g. the one a tackle is aimed at), each run by ``others_controller``
    others: list = dataclasses.field(default_factory=list)  # stuntman.sim.world.CharacterConfig
    others_controller: str = "balance"
    lead_in: LeadIn | None = None


@dataclasses.dataclass
class Command:
    """The output of one control tick.

    ``mode == "pd"``: ``target`` (rad) with per-joint ``kp`` (N m/rad) and ``kv`` (N m s/rad) for the
    position servos. ``mode == "torque"``: ``torque`` (N m). Arrays are in actuator order.
    """

    mode: str
    target: np.ndarray | None = None
    kp: np.ndarray | None = None
    kv: np.ndarray | None = None
    torque: np.ndarray | None = None


@dataclasses.dataclass(frozen=True)
class GainRow:
    joint: str  # hinge name without side suffix, or "*" for all others
    kp_per_nm: float  # stiffness per N m of the joint's strength (N m / rad per N m)
    kv_per_nm: float  # damping per N m of strength


def gain_vectors(info, rows: tuple[GainRow, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Per-actuator kp, kv from a gain table scaled by each joint's strength (for a scaled body: the
    size-scaled strength, kv also by the body's time scale; see ``characters.body``)."""
    strength = np.maximum(info.torque_lo, info.torque_hi)
    gs = getattr(info, "gain_strength", None)
    if gs is not None:
        strength = gs
    ts = getattr(info, "time_scale", 1.0)
    kp = np.zeros(info.nu)
    kv = np.zeros(info.nu)
    table = {r.joint: r for r in rows}
    for i, name in enumerate(info.hinges):
        base = name[:-2] if name[-2:] in ("_l", "_r") else name
        r = table.get(name) or table.get(base) or table.get("*")
        if r is None:
            raise KeyError(f"gain table has no row for {name} and no '*' row")
        kp[i] = r.kp_per_nm * strength[i]
        kv[i] = r.kv_per_nm * strength[i] * ts
    kp.setflags(write=False)  # read-only: the actuator bank then skips rewriting unchanged gains
    kv.setflags(write=False)
    return kp, kv


def torque_target(q: float, qd: float, tau: float, kp: float, kv: float) -> float:
    """The position-servo target that makes the servo apply torque ``tau`` now (N m): with force
    ``kp (target - q) - kv qd``, target = q + (tau + kv qd) / kp. The strength limit still clamps it."""
    return float(q) + (tau + kv * float(qd)) / kp


class Controller(abc.ABC):
    """Base class of every controller. See the module docstring for the contract."""

    name: ClassVar[str] = "controller"
    weight: ClassVar[int] = 10
    time_budget_s: ClassVar[float] = float("inf")
    characters: ClassVar[tuple[str, ...]] = ("skeleton3d", "terminator2d")

    pre: Condition = Always()
    post: Condition = Never()
    perf: Condition = Always()

    log = None  # set by the supervisor: log(t, event, controller, reason, scores=None)
    goal: Goal | None = None  # set by the supervisor on activation: the goal (command and args) it was chosen for
    eval_horizon_s: ClassVar[float] = 5.0  # evaluation: success must come within this (s) of the start
    accepts: ClassVar[tuple[str, ...]] = ()  # command words this controller takes while active (e.g. "stop")
    # True: on success it keeps control, holding its post-condition (balance, sit, default). False: a
    # transition controller that hands over on success (fall, step-to-stand, rise, get-ups).
    sustaining: ClassVar[bool] = True
    # a get-up route: the supervisor does not start it while another character is within this (m) of the
    # body or touching it; it waits and starts it once the way is clear (control.supervisor). None: no need.
    # The built-in get-ups leave it None: with 0.3 m the tackle target stood again in 3 of seeds 0-4 instead
    # of 4 (the tackler lies against it and never moves; no route yet crawls or rolls away from another body)
    space_clearance_m: ClassVar[float | None] = None
    # perturbation bounds for pre-condition sampling: large enough that both outcomes occur
    # tunables as data (stuntman.control.params): the params dataclass, and the stem of its params file
    # (default: ``name``); a controller with ``params_cls`` reads ``self.params.<field>``
    params_cls: ClassVar[type | None] = None
    params_name: ClassVar[str | None] = None
    sampling_bounds: ClassVar["object"] = None  # a learn.episode.PerturbationBounds; None: the default below  # command words this controller takes while active (e.g. "stop")

    @classmethod
    def nominal_start(cls, kind: str) -> "StartSpec":
        """The designer's nominal initial state for this controller (paper 4.2.2), used by
        ``stuntman evaluate`` and pre-condition sampling. Default: standing in the ``stand`` pose."""
        from stuntman.sim.world import CharacterConfig

        return StartSpec(CharacterConfig(kind=kind, name="c0"))

    @classmethod
    def start_variants(cls, kind: str) -> dict[str, "StartSpec"]:
        """Named alternative starts (e.g. a get-up controller's "prone" and "supine"); default none."""
        return {}

    def __init__(self, info, params=None):
        if info.kind not in self.characters:
            raise ValueError(f"controller {self.name!r} does not support {info.kind!r}; "
                             f"it supports: {', '.join(self.characters)}")
        self.info = info
        if self.params_cls is not None:
            self.params = resolve_params(type(self), params)
        elif params is not None:
            raise ValueError(f"controller {self.name!r} declares no params dataclass; it cannot take params")

    def adopt_conditions(self, owner: type, built: tuple) -> None:
        """Set this instance's ``pre``, ``post``, ``perf`` from ``built`` (made from ``self.params``), each
        one only where the class still has ``owner``'s (built from the default params): a subclass that
        declares its own condition keeps it."""
        for name, cond in zip(("pre", "post", "perf"), built):
            if getattr(type(self), name) is getattr(owner, name):
                setattr(self, name, cond)

    @classmethod
    def default_params(cls):
        """The params this class runs with when none are given (its params file, else the defaults)."""
        return load_default(cls)

    # --- the four questions -----------------------------------------------------------------------
    def preconditions(self, s, goal: Goal | None = None) -> int:
        return self.weight if self.pre.holds(s, goal) else 0

    def postconditions(self, s) -> bool:
        return self.post.holds(s, None)

    def expected_performance(self, s, t: float) -> bool:
        return t <= self.time_budget_s and self.perf.holds(s, None)

    @abc.abstractmethod
    def step(self, s) -> Command:
        """Action for this tick."""

    def on_activate(self, s) -> None:  # noqa: B027 - optional hook
        pass

    def on_command(self, word: str, args: tuple[str, ...] = ()) -> None:  # noqa: B027 - optional hook
        """A command word from ``accepts`` arrived while this controller is active (e.g. walk's "stop")."""

    def pre_tick(self, s, t: float) -> None:  # noqa: B027 - optional hook
        """Called on the active controller each tick before its conditions are queried (composites
        arbitrate among their children here)."""

    def on_deactivate(self, s) -> None:  # noqa: B027 - optional hook
        pass

    # --- explanations for the log ----------------------------------------------------------------
    def explain_pre(self, s, goal: Goal | None = None) -> dict[str, bool]:
        return self.pre.report(s, goal)

    def explain_post(self, s) -> str:
        """Why the post-conditions hold, for the success log line."""
        return "post-conditions hold: " + ", ".join(self.post.report(s, None))

    def why_failed(self, s, t: float) -> str:
        if t > self.time_budget_s:
            return f"time budget {self.time_budget_s:g}s exceeded"
        failed = self.perf.failed(s, None)
        return "expected performance failed: " + (", ".join(failed) if failed else "unspecified")

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r} on {self.info.kind}>"
