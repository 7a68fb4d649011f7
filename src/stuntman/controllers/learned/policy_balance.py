"""Learned policies as pool members: ``PolicyController`` and the named ``policy-balance``.

Description
    A ``PolicyController`` runs a policy file (``stuntman.controllers.learned.policy_file``: ONNX through onnxruntime, a
    metadata block, no pickle and no code from the file). Each tick it computes the body-relative observation
    of the sensors (``stuntman.controllers.learned.observation``: the learned features, heading frame, in units
    of the body's leg length and pendulum frequency), runs the network once, and turns its action
    into a servo command (``PDOffsetAction``: PD target offsets around the ``stand`` pose with the gains of
    the hand-written controller for the same skill), which the actuators clamp to the strength table like
    every other command. A file made for another character, observation spec or skill is refused with a
    one-line ``PolicyFileError`` when the controller is made.

    The policy's contract comes from the skill it serves (``SKILLS``), never from the file: its
    post-conditions are those of the hand-written controller for the skill, so success means the same
    physical state; its pre-conditions are a broad analytic region, refined by a learned SVM from
    ``stuntman learn sample`` / ``train`` like any controller; its expected performance fails when the body
    has fallen.

``policy-balance`` [terminator2d]
    Balance under pushes for the planar character, learned in ``stuntman/Balance2D-v0`` by imitation of
    ``balance`` (behaviour cloning + DAgger) and then PPO (``examples/policy-balance/train.py``), every
    episode on a body and floor drawn from ``evaluate --vary``'s distribution, observing the body-relative
    features; the committed file is ``stuntman/data/policies/balance2d.onnx`` (its metadata records the
    training: command, commit, seed, data size). ``evaluate --vary --trials 40``: 40/40 at seed 0, 39/40
    at seed 1 (the policy trained on the default body alone in absolute units: 3/40, 6/40).

    Pre-conditions: ``C_e`` both feet on the ground and nothing else touching it; ``C_b`` COM projection
    inside the support polygon and |COM velocity| < ``pre_com_speed_max_m_s``; ``R(q)`` trunk within
    ``pre_tilt_max_deg`` of vertical (a wider region than ``balance``'s: the learned model narrows it).
    Post-conditions: ``balance``'s (Appendix A). Expected performance: fails when a body other than the
    feet touches the ground or the trunk tilts more than ``fail_tilt_deg`` (``PolicyBalanceParams``).

Not in the default pool
    Policy controllers set ``default_pool = False``: a scenario includes one only by naming it in its pool,
    so no existing scenario changes.

Other policy files
    ``policy_controller_class(path, name)`` makes a controller class for any policy file whose skill is in
    ``SKILLS``; register it like any third-party controller (the ``stuntman.controllers`` entry-point group;
    see docs/policies.md) or give a bundle (``stuntman bundle export``) to a colleague.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import ClassVar

import numpy as np

from stuntman.control import conditions as C
from stuntman.control.controller import Command, Controller, StartSpec
from stuntman.control.params import Params

POLICY_DIR = Path(__file__).resolve().parent.parent.parent / "data" / "policies"  # stuntman/data/policies


@dataclasses.dataclass(frozen=True)
class PolicyBalanceParams(Params):
    """The balance skill's conditions for a learned policy (what it promises; the policy file is the control)."""

    pre_com_speed_max_m_s: float = 0.6  # a wider region than balance's: the learned model narrows it
    pre_tilt_max_deg: float = 20.0
    fail_tilt_deg: float = 45.0  # the environment's fall test (stuntman.envs.balance.FALL_TILT_DEG)


@dataclasses.dataclass(frozen=True)
class Skill:
    """What a policy for a skill promises: the conditions of the controller contract."""

    reference: str  # the hand-written controller for the same goal (nominal start, post-conditions)
    pre: object
    post: object
    perf: object
    weight: int
    sustaining: bool
    eval_horizon_s: float


def _balance_skill(p: PolicyBalanceParams = PolicyBalanceParams()) -> Skill:
    from stuntman.controllers.standing.balance import Balance

    pre = (C.feet_on_ground() & C.only_feet_touch() & C.com_in_support() & C.com_speed_below(p.pre_com_speed_max_m_s)
           & C.trunk_tilt_below(p.pre_tilt_max_deg))
    perf = C.only_feet_touch() & C.trunk_tilt_below(p.fail_tilt_deg)
    return Skill("balance", pre, Balance.post, perf, Balance.weight, True, Balance.eval_horizon_s)


SKILLS = {"balance": _balance_skill}


class PolicyController(Controller):
    """Base of the learned-policy controllers (see the module docstring). Subclasses set ``name``,
    ``characters``, ``skill`` and ``policy_file`` (absolute, or a file name in ``POLICY_DIR``)."""

    builtin = False  # this base is no pool member; its named subclasses are
    default_pool = False  # only scenarios that name a policy controller get it
    skill: ClassVar[str] = "balance"
    policy_file: ClassVar[str | None] = None

    @classmethod
    def policy_path(cls) -> Path:
        if cls.policy_file is None:
            raise ValueError(f"{cls.__qualname__} names no policy file")
        p = Path(cls.policy_file)
        return p if p.is_absolute() else POLICY_DIR / p

    @classmethod
    def nominal_start(cls, kind: str) -> StartSpec:
        from stuntman.controllers import registry as creg

        return creg.get_class(SKILLS[cls.skill]().reference, kind).nominal_start(kind)

    def __init__(self, info):
        super().__init__(info)
        from stuntman.controllers.learned.policy_file import load_policy

        self.policy = load_policy(self.policy_path(), info, skill=self.skill)
        self.serves = SKILLS[self.skill]().reference  # the goal it shares (supervisor: rank_by_success)
        self._x = np.zeros(len(self.policy.meta["observation"]["names"]), dtype=np.float32)

    @property
    def provenance(self) -> dict:
        return dict(self.policy.meta["provenance"])

    def step(self, s) -> Command:
        self._x[:] = self.policy.observe(s)
        return self.policy.action.command(self.policy.act(self._x))


def _with_skill(ns: dict, skill: str) -> dict:
    sk = SKILLS[skill]()
    ns.update(skill=skill, pre=sk.pre, post=sk.post, perf=sk.perf, weight=sk.weight, sustaining=sk.sustaining,
              eval_horizon_s=sk.eval_horizon_s)
    return ns


_BALANCE = SKILLS["balance"]()


class PolicyBalance(PolicyController):
    __doc__ = __doc__
    builtin = True
    name = "policy-balance"
    characters = ("terminator2d",)
    policy_file = "balance2d.onnx"
    skill = "balance"
    pre, post, perf = _BALANCE.pre, _BALANCE.post, _BALANCE.perf
    weight, sustaining, eval_horizon_s = _BALANCE.weight, _BALANCE.sustaining, _BALANCE.eval_horizon_s


def policy_controller_class(path: str | Path, name: str | None = None) -> type[PolicyController]:
    """A controller class running the policy file ``path`` (its skill and character from the metadata);
    raises ``PolicyFileError`` for a file that is not a stuntman policy or serves an unknown skill."""
    from stuntman.controllers.learned.policy_file import PolicyFileError, read_metadata

    path = Path(path).resolve()
    meta = read_metadata(path)
    skill = meta.get("skill")
    if skill not in SKILLS:
        raise PolicyFileError(f"{path.name} serves skill {skill!r}; valid: {', '.join(SKILLS)}")
    ns = _with_skill({"name": name or f"policy-{skill}", "characters": (meta["character"],),
                      "policy_file": str(path), "builtin": False, "__module__": __name__}, skill)
    return type(f"Policy_{ns['name'].replace('-', '_')}", (PolicyController,), ns)
