"""Declared perturbations: the only external forces a run ever applies. Each one is a logged event.

``Push``: a constant force on the pelvis (applied at its centre of mass) with a magnitude (N), a
horizontal direction relative to the character's heading at the push's start (0 deg forward, 90 deg to
its left), and a duration (s).

``Throw``: the scene's ball is launched at a character's head: it is placed ``distance_m`` in front of the
head (along the character's heading, at head height) and given the ballistic velocity that reaches the
head position after ``distance_m / speed_mps`` seconds. Only the ball's state is written (the audit checks
that no other state changed); from then on the ball hits the character through ordinary contact.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

DIRECTIONS_DEG = {"forward": 0.0, "front": 0.0, "back": 180.0, "backward": 180.0, "left": 90.0,
                  "right": -90.0}
DEFAULT_PUSH_DURATION_S = 0.2
MAX_PUSH_FORCE_N = 10000.0  # a 20 ms shove of this size is a collision-like knock-down (200 N s)
DEFAULT_THROW_DISTANCE_M = 3.0
MAX_THROW_SPEED_MPS = 40.0


def parse_direction(word: str, planar: bool) -> float:
    """Direction word or angle in degrees -> degrees relative to heading."""
    w = word.lower()
    if w in DIRECTIONS_DEG:
        deg = DIRECTIONS_DEG[w]
    else:
        try:
            deg = float(w)
        except ValueError:
            raise ValueError(f"bad push direction {word!r}; valid: {', '.join(DIRECTIONS_DEG)} "
                             "or an angle in degrees (0 forward, 90 left)") from None
    if planar and not (math.isclose(deg % 180.0, 0.0, abs_tol=1e-9)):
        raise ValueError(f"push direction {word!r} is out of the plane of the planar character; "
                         "valid: forward, back (or 0, 180)")
    return deg


@dataclasses.dataclass
class Push:
    character: str
    t_start: float
    magnitude_n: float
    direction_deg: float
    duration_s: float = DEFAULT_PUSH_DURATION_S
    force_world: np.ndarray | None = None  # fixed at the start from the heading then

    @property
    def t_end(self) -> float:
        return self.t_start + self.duration_s

    def describe(self) -> str:
        return (f"push {self.magnitude_n:g} N at {self.direction_deg:g} deg from heading for "
                f"{self.duration_s:g} s on the pelvis")


@dataclasses.dataclass
class Throw:
    character: str
    t_start: float
    speed_mps: float
    distance_m: float = DEFAULT_THROW_DISTANCE_M
    height_offset_m: float = 0.0  # aim above (+) or below (-) the head's centre of mass

    def describe(self) -> str:
        return (f"ball thrown at the head at {self.speed_mps:g} m/s from {self.distance_m:g} m "
                f"(aim {self.height_offset_m:+g} m)")


def launch(model, data, ball_body: int, target: np.ndarray, heading_rad: float, throw: Throw) -> tuple[np.ndarray, np.ndarray]:
    """Write the ball's launch state (free joint qpos/qvel); returns (position, velocity)."""
    if not (0 < throw.speed_mps <= MAX_THROW_SPEED_MPS and 0.5 <= throw.distance_m <= 20.0):
        raise ValueError(f"throw speed must be in (0, {MAX_THROW_SPEED_MPS:g}] m/s and distance in [0.5, 20] m")
    direction = np.array([math.cos(heading_rad), math.sin(heading_rad), 0.0])
    aim = target + np.array([0.0, 0.0, throw.height_offset_m])
    p0 = aim + throw.distance_m * direction
    flight = throw.distance_m / throw.speed_mps
    g = -float(model.opt.gravity[2])
    v0 = (aim - p0) / flight + np.array([0.0, 0.0, 0.5 * g * flight])
    jnt = model.body_jntadr[ball_body]
    qa, da = model.jnt_qposadr[jnt], model.jnt_dofadr[jnt]
    data.qpos[qa:qa + 3] = p0
    data.qpos[qa + 3:qa + 7] = [1.0, 0.0, 0.0, 0.0]
    data.qvel[da:da + 3] = v0
    data.qvel[da + 3:da + 6] = 0.0
    return p0, v0


class Perturbations:
    """Holds declared perturbations and writes their forces into ``xfrc_applied`` each control tick."""

    def __init__(self, world):
        self.world = world
        self.expected = np.zeros_like(world.data.xfrc_applied)  # what the audit expects to find
        self.active: list[Push] = []
        self.log: list[Push] = []
        self._applied = False  # whether the last apply() wrote a non-zero force

    def add_push(self, push: Push, heading_rad: float) -> None:
        if not (0 < push.magnitude_n <= MAX_PUSH_FORCE_N and push.duration_s > 0):
            raise ValueError(f"push magnitude must be in (0, {MAX_PUSH_FORCE_N:g}] N and duration > 0")
        a = heading_rad + math.radians(push.direction_deg)
        push.force_world = push.magnitude_n * np.array([math.cos(a), math.sin(a), 0.0])
        self.active.append(push)
        self.log.append(push)

    def apply(self, t: float) -> None:
        if not self.active and not self._applied:
            return
        self.expected[:] = 0.0
        keep = []
        for p in self.active:
            if t < p.t_end - 1e-9:
                body = self.world.character(p.character).root_body
                self.expected[body, :3] += p.force_world
                keep.append(p)
        self.active = keep
        self._applied = bool(keep)
        np.copyto(self.world.data.xfrc_applied, self.expected)
