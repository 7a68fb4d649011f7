"""Declared perturbations: the only external forces a run ever applies. Each one is a logged event.

``Push``: a constant force on the pelvis (applied at its centre of mass) with a magnitude (N), a
horizontal direction relative to the character's heading at the push's start (0 deg forward, 90 deg to
its left), and a duration (s).

``Throw``: the scene's ball is launched at a character's head: it is placed ``distance_m`` in front of the
head (along the character's heading, at head height) and given the ballistic velocity that reaches the
head position after ``distance_m / speed_mps`` seconds. Only the ball's state is written (the audit checks
that no other state changed); from then on the ball hits the character through ordinary contact.

Limits, checked when a command is parsed (``push_from_args`` / ``throw_from_args``, raising ValueError
with a one-line message) and again where the perturbation is applied:

* a push's magnitude is finite and in (0, ``MAX_PUSH_FORCE_N``], its duration finite and in
  (0, ``MAX_PUSH_DURATION_S``], its direction a word or a finite angle;
* the total external load on one character at any instant, the sum of the magnitudes of the pushes
  acting on it, is at most ``MAX_TOTAL_PUSH_FORCE_N`` (``check_push_load`` refuses a script whose
  overlapping pushes exceed it; ``Perturbations.apply`` scales a body's summed force down to it as a
  guard, which a validated script never triggers);
* a throw's speed is in (0, ``MAX_THROW_SPEED_MPS``], its distance in [``MIN_THROW_DISTANCE_M``,
  ``MAX_THROW_DISTANCE_M``] and its height offset within +-``MAX_THROW_HEIGHT_OFFSET_M``.

A push within these limits can still be more than the simulation can integrate (9 kN for 5 s drives the
pelvis to hundreds of m/s): that is not refused here but detected as divergence by the audit
(``Audit.diverged`` after every physics chunk), and the run stops with status ``unstable``, exit 3, its
record complete. The limits bound what a command may ask for; the divergence check bounds what the
engine is asked to integrate. Why not refuse by impulse instead: any impulse limit low enough to keep
MuJoCo stable in every pose would be arbitrary and would refuse physically meaningful knock-downs; the
engine's own divergence is the reliable criterion. Example (issue 12): ``stand-3d --command "0.5 push
10000 back 5"`` is refused (exit 2) because with the scenario's own 80 N push at 2 s the load would be
10,080 N; ``"0.5 push 9000 back 5"`` is accepted and ends unstable at about 3.3 s (exit 3, record kept),
where it used to segfault (exit 139, only events.jsonl left).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

DIRECTIONS_DEG = {"forward": 0.0, "front": 0.0, "back": 180.0, "backward": 180.0, "left": 90.0,
                  "right": -90.0}
DEFAULT_PUSH_DURATION_S = 0.2
MAX_PUSH_FORCE_N = 10000.0  # a 20 ms shove of this size is a collision-like knock-down (200 N s)
MAX_PUSH_DURATION_S = 60.0  # a sustained push (a lean, a gust) lasts seconds, not minutes
MAX_TOTAL_PUSH_FORCE_N = MAX_PUSH_FORCE_N  # sum of the pushes acting on one character at any instant
DEFAULT_THROW_DISTANCE_M = 3.0
MAX_THROW_SPEED_MPS = 40.0
MIN_THROW_DISTANCE_M = 0.5
MAX_THROW_DISTANCE_M = 20.0
MAX_THROW_HEIGHT_OFFSET_M = 2.0


def parse_direction(word: str, planar: bool) -> float:
    """Direction word or angle in degrees -> degrees relative to heading."""
    w = word.lower()
    if w in DIRECTIONS_DEG:
        deg = DIRECTIONS_DEG[w]
    else:
        try:
            deg = float(w)
        except ValueError:
            deg = math.nan
        if not math.isfinite(deg):
            raise ValueError(f"bad push direction {word!r}; valid: {', '.join(DIRECTIONS_DEG)} "
                             "or a finite angle in degrees (0 forward, 90 left)")
    if planar and not (math.isclose(deg % 180.0, 0.0, abs_tol=1e-9)):
        raise ValueError(f"push direction {word!r} is out of the plane of the planar character; "
                         "valid: forward, back (or 0, 180)")
    return deg


def _number(text: str, what: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ValueError(f"{what} {text!r} is not a number") from None
    if not math.isfinite(v):
        raise ValueError(f"{what} {text!r} is not finite")
    return v


def push_from_args(character: str, t: float, args: tuple[str, ...], planar: bool) -> "Push":
    """The push that ``push MAGNITUDE_N DIRECTION [DURATION_S]`` asks for, every argument checked against
    the limits above (ValueError with a one-line message otherwise)."""
    if len(args) not in (2, 3):
        raise ValueError("expected 'push MAGNITUDE_N DIRECTION [DURATION_S]'")
    mag = _number(args[0], "magnitude")
    if not 0 < mag <= MAX_PUSH_FORCE_N:
        raise ValueError(f"magnitude {mag:g} N is outside (0, {MAX_PUSH_FORCE_N:g}] N")
    deg = parse_direction(args[1], planar)
    dur = _number(args[2], "duration") if len(args) == 3 else DEFAULT_PUSH_DURATION_S
    if not 0 < dur <= MAX_PUSH_DURATION_S:
        raise ValueError(f"duration {dur:g} s is outside (0, {MAX_PUSH_DURATION_S:g}] s")
    return Push(character, t, mag, deg, dur)


def throw_from_args(character: str, t: float, args: tuple[str, ...]) -> "Throw":
    """The throw that ``throw SPEED_MPS [DISTANCE_M [HEIGHT_OFFSET_M]]`` asks for, checked against the limits."""
    if not 1 <= len(args) <= 3:
        raise ValueError("expected 'throw SPEED_MPS [DISTANCE_M [HEIGHT_OFFSET_M]]'")
    speed = _number(args[0], "speed")
    if not 0 < speed <= MAX_THROW_SPEED_MPS:
        raise ValueError(f"speed {speed:g} m/s is outside (0, {MAX_THROW_SPEED_MPS:g}] m/s")
    dist = _number(args[1], "distance") if len(args) >= 2 else DEFAULT_THROW_DISTANCE_M
    if not MIN_THROW_DISTANCE_M <= dist <= MAX_THROW_DISTANCE_M:
        raise ValueError(f"distance {dist:g} m is outside [{MIN_THROW_DISTANCE_M:g}, {MAX_THROW_DISTANCE_M:g}] m")
    height = _number(args[2], "height offset") if len(args) == 3 else 0.0
    if not abs(height) <= MAX_THROW_HEIGHT_OFFSET_M:
        raise ValueError(f"height offset {height:g} m is outside +-{MAX_THROW_HEIGHT_OFFSET_M:g} m")
    return Throw(character, t, speed, dist, height)


def peak_push_load(pushes: list[tuple[float, float, float]], slack_s: float = 0.0) -> tuple[float, float]:
    """Largest sum of magnitudes of simultaneously acting pushes, and when: ``pushes`` are
    (t_start_s, duration_s, magnitude_n) on one character; each is taken to last ``slack_s`` longer (a
    push acts from the control tick that reaches its time, up to one tick late)."""
    edges = []
    for t0, dur, mag in pushes:
        edges.append((t0, 1, mag))
        edges.append((t0 + dur + slack_s, 0, -mag))  # ends sort before starts at the same instant
    edges.sort()
    load = peak = 0.0
    when = 0.0
    for t, _, dm in edges:
        load += dm
        if load > peak + 1e-9:
            peak, when = load, t
    return peak, when


@dataclasses.dataclass(frozen=True)
class PerturbationBounds:
    """Bounds of the paper's perturbation process (the push a sampled or evaluated episode draws: force up to
    ``force_max_n`` for ``duration_s``, servo targets offset by up to ``target_offset_rad``). Defaults are the
    'small perturbations' of evaluate; a controller may declare its own (``sampling_bounds``)."""

    force_max_n: float = 40.0
    duration_s: float = 0.3
    target_offset_rad: float = 0.03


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
    if not (0 < throw.speed_mps <= MAX_THROW_SPEED_MPS
            and MIN_THROW_DISTANCE_M <= throw.distance_m <= MAX_THROW_DISTANCE_M
            and abs(throw.height_offset_m) <= MAX_THROW_HEIGHT_OFFSET_M):
        raise ValueError(f"throw speed must be in (0, {MAX_THROW_SPEED_MPS:g}] m/s, distance in "
                         f"[{MIN_THROW_DISTANCE_M:g}, {MAX_THROW_DISTANCE_M:g}] m and height offset within "
                         f"+-{MAX_THROW_HEIGHT_OFFSET_M:g} m")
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
    """Holds declared perturbations and writes their forces into ``xfrc_applied`` each control tick.

    ``peak_force_n[character]`` is the largest total push force (N) that acted on the character at any
    tick; ``capped`` counts the ticks at which the summed force on a body exceeded
    ``MAX_TOTAL_PUSH_FORCE_N`` and was scaled down to it (never, for a validated script)."""

    def __init__(self, world):
        self.world = world
        self.expected = np.zeros_like(world.data.xfrc_applied)  # what the audit expects to find
        self.active: list[Push] = []
        self.n_pushes = 0  # pushes added so far (the pushes themselves are in the event log)
        self.peak_force_n = {c.name: 0.0 for c in world.characters}
        self.capped = 0
        self._applied = False  # whether the last apply() wrote a non-zero force

    def add_push(self, push: Push, heading_rad: float) -> None:
        if not (0 < push.magnitude_n <= MAX_PUSH_FORCE_N and 0 < push.duration_s <= MAX_PUSH_DURATION_S
                and math.isfinite(push.direction_deg)):
            raise ValueError(f"push magnitude must be in (0, {MAX_PUSH_FORCE_N:g}] N, duration in "
                             f"(0, {MAX_PUSH_DURATION_S:g}] s and the direction finite")
        a = heading_rad + math.radians(push.direction_deg)
        push.force_world = push.magnitude_n * np.array([math.cos(a), math.sin(a), 0.0])
        self.active.append(push)
        self.n_pushes += 1

    def apply(self, t: float) -> None:
        if not self.active and not self._applied:
            return
        self.expected[:] = 0.0
        keep = []
        bodies = {}
        for p in self.active:
            if t < p.t_end - 1e-9:
                body = self.world.character(p.character).root_body
                self.expected[body, :3] += p.force_world
                bodies[body] = p.character
                keep.append(p)
        for body, character in bodies.items():  # the total-load guard
            f = float(np.linalg.norm(self.expected[body, :3]))
            if f > MAX_TOTAL_PUSH_FORCE_N:
                self.expected[body, :3] *= MAX_TOTAL_PUSH_FORCE_N / f
                f = MAX_TOTAL_PUSH_FORCE_N
                self.capped += 1
            if f > self.peak_force_n[character]:
                self.peak_force_n[character] = f
        self.active = keep
        self._applied = bool(keep)
        np.copyto(self.world.data.xfrc_applied, self.expected)
