"""Runs a scenario: the control loop of Fig. 2 (``stuntman.sim.loop.Stepper``), once per control tick of
``CONTROL_DT_S``, with a supervisor per character as the command source.

    world --(SensorSuite.update)--> sensors --(Supervisor.tick)--> active controller.step --> Command
          --(ActuatorBank.apply)--> actuators --(mj_step, 2 chunks of RECORD_DT_S)--> world
          --> record (after each chunk) + audit (around the tick's steps)

Timed commands and perturbations are dispatched at the start of the tick whose time reaches them. The
record is written as the run goes (``model.xml`` and a ``status: "running"`` summary first, then events and
trajectory parts, see ``stuntman.sim.record``) and completed at the end (summary, trajectory.npz,
timeline, plots, video: ``scenarios.record_writer``, the only part of a run that renders); memory does not
grow with the run's length.

Safety: every command is validated completely before anything is simulated or written (``_validate``:
verbs, characters, the ``sim.perturb`` limits on push/throw arguments, the total push load at any
instant, at most ``MAX_COMMANDS`` commands), the duration is finite and at most ``MAX_DURATION_S``, and
the output directory must be creatable (not under a pseudo filesystem such as ``/proc``, not under a
regular file). After every physics chunk the audit checks for divergence (``Audit.diverged``); an
unstable run stops cleanly before the engine can crash, keeps what it recorded and reports
``status: "unstable"``. ``run(..., handle_signals=True)`` (the CLI) turns SIGINT/SIGTERM into a clean
stop with ``status: "interrupted"`` and the record written.
"""

from __future__ import annotations

import dataclasses
import datetime
import math
import os
import signal
import time
from pathlib import Path
from typing import Iterable

import mujoco
import numpy as np

from stuntman.characters.body import body_summary
from stuntman.control.actuation import ActuatorBank
from stuntman.control.commands import MAX_COMMANDS, PERTURBATION_VERBS, CommandError, TimedCommand, parse
from stuntman.control.supervisor import ARBITRATIONS, Supervisor
from stuntman.controllers import registry as controller_registry
from stuntman.scenarios import overrides as scenario_overrides
from stuntman.scenarios import registry as scenario_registry
from stuntman.scenarios.base import Scenario
from stuntman.scenarios.record_writer import write_record
from stuntman.sim.audit import Audit
from stuntman.sim.constants import CONTROL_DT_S, RECORD_DT_S
from stuntman.sim.databuf import DataView
from stuntman.outpaths import nearest_existing, pseudo_filesystem
from stuntman.sim.loop import Stepper
from stuntman.sim.perturb import (MAX_TOTAL_PUSH_FORCE_N, Perturbations, launch, peak_push_load, push_from_args,
                                   throw_from_args)
from stuntman.sim.record import PARTS_DIR, EventLog, LazyEvents, LazyTrajectory, Trajectory, write_json
from stuntman.sim.loads import Loads
from stuntman.sim.sensors import SensorSuite
from stuntman.sim.world import World

RUNS_DIR = Path("runs")
MAX_DURATION_S = 86400.0  # one simulated day (= control.commands.MAX_COMMAND_TIME_S); the soak runs 6 h


class RunDirError(ValueError):
    pass


@dataclasses.dataclass
class Run:
    """The result of a run, with the same data as its run directory."""

    scenario: str
    seed: int
    out_dir: Path | None
    status: str  # "ok", "unstable" or "interrupted"
    events: list[dict]  # a written run: read from its events.jsonl on first use (record.LazyEvents)
    summary: dict
    trajectory: dict[str, np.ndarray]  # a written run: members read from the record on first use
    world: World
    loads: dict[str, np.ndarray] | None = None  # the loads audit's time series (sim.loads; loads.npz)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def sequence(self, character: str | None = None) -> list[str]:
        c = character or next(iter(self.summary["characters"]))
        return self.summary["characters"][c]["sequence"]


def check_out(out: str | Path) -> Path:
    """``Path(out)`` if a run record can be made there (RunDirError otherwise, one line): not an existing
    non-empty directory or a file, not under /proc, /sys or /dev, no regular file among its parents,
    and its nearest existing parent a writable directory."""
    path = Path(out)
    try:
        resolved = path.resolve()
    except (OSError, RuntimeError) as e:
        raise RunDirError(f"--out {str(path)!r} cannot be resolved: {e}") from None
    pseudo = pseudo_filesystem(resolved)
    if pseudo is not None:
        raise RunDirError(f"--out {str(path)!r} is under {pseudo}, a pseudo filesystem; choose a directory "
                          "on a real disk")
    if path.exists() and (not path.is_dir() or any(path.iterdir())):
        raise RunDirError(f"output directory {str(path)!r} exists and is not empty; choose another --out "
                          "(runs are never overwritten)")
    parent, problem = nearest_existing(resolved)
    if problem == "file":
        raise RunDirError(f"--out {str(path)!r} is under {str(parent)!r}, which is a file, not a directory")
    if problem is not None:
        raise RunDirError(f"--out {str(path)!r}: {str(parent)!r} is not writable")
    return path


def _prepare_out(out: str | Path | None, scenario: str, seed: int) -> Path:
    if out is None:
        stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S-%f")
        path = check_out(RUNS_DIR / f"{scenario}-seed{seed}-{stamp}")
    else:
        path = check_out(out)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise RunDirError(f"cannot create the run directory {str(path)!r}: {e.strerror or e}") from None
    return path


def check_duration(duration: float) -> float:
    """``duration`` (s) as a float if finite and in (0, MAX_DURATION_S]; CommandError otherwise."""
    try:
        d = float(duration)
    except (TypeError, ValueError):
        raise CommandError(f"--duration {duration!r} is not a number") from None
    if not (math.isfinite(d) and 0 < d <= MAX_DURATION_S):
        raise CommandError(f"--duration must be a positive, finite number of seconds, at most {MAX_DURATION_S:g} "
                           f"(one simulated day); got {duration!r}")
    return d


def _pool_edits(edits: Iterable[str], world: World) -> list[tuple[str | None, str, str]]:
    """``--pool`` edits as (character or None for all, "+" or "-", controller name); KeyError if malformed."""
    out = []
    chars = [ch.name for ch in world.characters]
    for e in edits:
        who, _, what = str(e).strip().rpartition(":")
        who, what = who.strip() or None, what.strip()
        if who is not None and who not in chars:
            raise KeyError(controller_registry.unknown("character", who, chars) + f" (in --pool {e!r})")
        if len(what) < 2 or what[0] not in "+-":
            raise KeyError(f"--pool {e!r} must be +NAME (add a controller) or -NAME (remove one), optionally "
                           "prefixed by a character (c0:+NAME)")
        out.append((who, what[0], what[1:]))
    return out


def _pools(sc: Scenario, world: World, edits: Iterable[str] = ()) -> dict[str, list]:
    """Each character's controllers: the scenario's pool (default: every registered controller for its
    kind), changed by ``edits`` (``--pool``): ``+NAME`` appends a controller to the pool of every character
    whose kind it supports (appended, so it loses score ties), ``-NAME`` removes one; ``c0:+NAME`` changes
    one character's pool. KeyError (one line, naming the valid choices) for an unknown name, a controller
    no character supports, removing one not in the pool, or removing the fallback."""
    edits = _pool_edits(edits, world)
    names = {ch.name: list(sc.pools.get(ch.name) or controller_registry.pool_names(ch.info.kind))
             for ch in world.characters}
    for who, op, name in edits:
        targets = [ch for ch in world.characters if who in (None, ch.name)]
        if op == "+":
            supported = [ch for ch in targets if name in controller_registry.names(ch.info.kind)]
            if not supported:  # unknown name (did you mean), or no character of a kind it supports
                controller_registry.lookup(name, targets[0].info.kind)
            for ch in supported:
                if name not in names[ch.name]:
                    names[ch.name].append(name)
        else:
            if name == sc.fallback:
                raise KeyError(f"--pool -{name}: {name!r} is the scenario's fallback and cannot be removed")
            having = [ch for ch in targets if name in names[ch.name]]
            if not having:
                pool = names[targets[0].name]
                raise KeyError(f"--pool -{name}: {controller_registry.did_you_mean(name, pool)}{name!r} is not in "
                               f"{targets[0].name}'s pool; it has: {', '.join(pool)}")
            for ch in having:
                names[ch.name].remove(name)
    return {ch.name: [controller_registry.make(n, ch.info) for n in names[ch.name]] for ch in world.characters}


def _validate(cmds: list[TimedCommand], world: World, pools: dict[str, list],
              active: list[TimedCommand] = ()) -> list[TimedCommand]:
    """The commands with their character filled in, sorted by time; CommandError (one line) for an unknown
    character or verb, a malformed or out-of-limit push/throw, more than MAX_COMMANDS commands, or pushes
    that together would exceed MAX_TOTAL_PUSH_FORCE_N on one character at some instant (``active``: commands
    already accepted, counted in that sum)."""
    if len(cmds) + len(active) > MAX_COMMANDS:
        raise CommandError(f"too many commands: {len(cmds) + len(active)}; the maximum per run is {MAX_COMMANDS}")
    out = []
    first = world.characters[0].name
    for c in cmds:
        who = c.character or first
        if who not in pools:
            raise CommandError(f"unknown character {who!r} in command {c.text()!r}; "
                               f"{controller_registry.did_you_mean(who, pools)}valid: {', '.join(pools)}")
        valid = [x.name for x in pools[who]]
        valid += [w for x in pools[who] for w in x.accepts if w not in valid] + list(PERTURBATION_VERBS)
        if c.verb not in valid:
            hint = controller_registry.did_you_mean(c.verb, valid)
            if not hint and c.verb in controller_registry.names(world.character(who).info.kind):
                hint = f"{c.verb!r} is not in {who}'s pool (add it with --pool +{c.verb}); "
            raise CommandError(f"unknown command {c.verb!r} in {c.text()!r}; {hint}valid: {', '.join(valid)}")
        if c.verb == "throw":
            if not any(p.kind == "ball" for p in world.prop_configs):
                raise CommandError(f"'throw' in {c.text()!r} needs a ball in the scene; this scenario has props: "
                                   f"{', '.join(p.kind for p in world.prop_configs) or 'none'}")
            try:
                throw_from_args(who, c.t, c.args)
            except ValueError as e:
                raise CommandError(f"malformed throw {c.text()!r}: {e}") from None
        if c.verb == "push":
            try:
                push_from_args(who, c.t, c.args, world.character(who).info.planar)
            except ValueError as e:
                raise CommandError(f"malformed push {c.text()!r}: {e}") from None
        out.append(dataclasses.replace(c, character=who))
    _check_push_load(out + list(active), world)
    return sorted(out, key=lambda c: c.t)


def _check_push_load(cmds: list[TimedCommand], world: World) -> None:
    """CommandError if the pushes on some character would add up to more than MAX_TOTAL_PUSH_FORCE_N at some
    instant (each push counted one control tick longer: it acts from the tick that reaches its time)."""
    by_char: dict[str, list] = {}
    for c in cmds:
        if c.verb == "push":
            p = push_from_args(c.character, c.t, c.args, world.character(c.character).info.planar)
            by_char.setdefault(c.character, []).append((p.t_start, p.duration_s, p.magnitude_n))
    for who, pushes in by_char.items():
        if len(pushes) < 2:
            continue
        peak, when = peak_push_load(pushes, slack_s=CONTROL_DT_S)
        if peak > MAX_TOTAL_PUSH_FORCE_N + 1e-9:
            raise CommandError(f"overlapping pushes on {who} add up to {peak:g} N at t={when:g} s; the total "
                               f"external load on a character is at most {MAX_TOTAL_PUSH_FORCE_N:g} N")


class Session:
    """A run in progress: set up from a scenario, advanced one control tick at a time, finished into a
    ``Run`` (and its record). ``run()`` drives it to the end; ``stuntman play`` drives it in real time and
    feeds it typed commands with ``submit``."""

    def __init__(self, scenario: str | Scenario, seed: int = 0, out: str | Path | None = None,
                 commands: Iterable[str | TimedCommand] = (), duration: float | None = None, write: bool = True,
                 params: dict | None = None, learned: str | Path | None = None, pool: Iterable[str] = (),
                 arbitration: str = "score", clock=time.perf_counter):
        """``clock``: the timer of the speed figures (the tick's wall time and the time inside ``mj_step``);
        ``benchmarks/bench_stand.py --cpu`` passes the thread CPU clock, steadier on a shared machine."""
        self._clock = clock
        if arbitration not in ARBITRATIONS:
            raise KeyError(f"unknown arbitration {arbitration!r}; valid: {', '.join(ARBITRATIONS)}")
        if arbitration == "success" and learned is None:
            raise KeyError("arbitration 'success' ranks controllers by their learned success probabilities: "
                           "give the models with --learned")
        if duration is not None:
            duration = check_duration(duration)
        if out is not None and write:
            check_out(out)
        over, params = scenario_overrides.split(params)  # height, mass, sex, friction: every scenario takes them
        sc = scenario_registry.get(scenario, **params) if isinstance(scenario, str) else scenario
        scenario_overrides.apply(sc, over)
        self.scenario, self.seed = sc, seed
        rng = np.random.default_rng(seed)
        for cfg in sc.characters:
            cfg.joint_noise_rad = sc.joint_noise_rad
        self.world = world = World(sc.characters, sc.props, sc.floor_friction, sc.floor_contact)
        self.pools = pools = _pools(sc, world, pool)
        self.learned: dict[str, list[str]] = {}
        self.learned_models: list[dict] = []  # what --learned attached: controller, character, kind, source
        if learned is not None:
            from stuntman.learn.online import attach_learned

            self.learned, self.learned_models = attach_learned(world.characters, pools, learned)
            if arbitration == "success":
                from stuntman.learn.success import attach_success

                attach_success(world.characters, pools, learned)
        self.arbitration = arbitration
        jitter = float(rng.uniform(0.0, sc.command_jitter_s)) if sc.command_jitter_s > 0 else 0.0
        script = [parse(line, f"{sc.name} script") for line in sc.script]
        script = [dataclasses.replace(c, t=c.t + jitter) for c in script]
        extra = [c if isinstance(c, TimedCommand) else parse(c, "--command") for c in commands]
        self.queue = _validate(script + extra, world, pools)
        self.duration = check_duration(duration if duration is not None else sc.duration_s)
        self.out_dir = _prepare_out(out, sc.name, seed) if write else None

        world.reset(rng)
        m, d = self.m, self.d = world.model, world.data
        if self.out_dir is not None:  # first the model and a provisional summary: a killed run stays readable
            (self.out_dir / "model.xml").write_text(world.to_xml())
            write_json(self.out_dir / "summary.json", {"scenario": sc.name, "seed": seed, "status": "running",
                                                       "duration": self.duration})
        self.log = EventLog(self.out_dir / "events.jsonl" if self.out_dir else None, keep=self.out_dir is None)
        self.sensors = SensorSuite(world)
        self.sups = [Supervisor(ch.name, pools[ch.name], sc.fallback, self.log, arbitration)
                     for ch in world.characters]
        self.banks = [ActuatorBank(m, d, ch) for ch in world.characters]
        self.perturb = Perturbations(world)
        self.steps_per_chunk = max(1, int(round(RECORD_DT_S / m.opt.timestep)))
        self.chunks_per_tick = max(1, int(round(CONTROL_DT_S / RECORD_DT_S)))
        self.n_ticks = int(math.ceil(self.duration / (self.steps_per_chunk * self.chunks_per_tick * m.opt.timestep)
                                     - 1e-9))
        names = {ch.name: [c.name for c in pools[ch.name]] for ch in world.characters}
        self.index = {ch.name: {n: i for i, n in enumerate(names[ch.name])} for ch in world.characters}
        self.traj = Trajectory(m.nq, m.nv, [ch.name for ch in world.characters], names,
                               parts_dir=self.out_dir / PARTS_DIR if self.out_dir else None,
                               score_sources={ch.name: (sup.score_times, sup.score_history)
                                              for ch, sup in zip(world.characters, self.sups)})
        self.sensors.update()
        self.audit = Audit(world)
        self.loads = Loads(world, self.n_ticks * self.chunks_per_tick, self.steps_per_chunk,  # steps the physics
                           clock=clock)
        self.stepper = Stepper(world, self.perturb, self.audit, self.banks, self.chunks_per_tick, self.steps_per_chunk,
                               loads=self.loads)
        self._active: list[int] = []  # the active controller's pool index per character, this tick
        self._active_key: list[tuple] = [(None, None, -1)] * len(world.characters)  # (controller, its name, index)
        # a trajectory sample is one take from a flat view of MjData: qpos, qvel and each character's COM
        # (subtree_com of its root: what its "com" sensor copies, so the same values the sensors read)
        view = DataView(d, ("qpos", "qvel", "subtree_com"))
        self._sample_flat = view.flat
        self._sample_idx = np.array(
            view.index("qpos", range(m.nq)) + view.index("qvel", range(m.nv))
            + [j for ch in world.characters for j in view.index("subtree_com", range(3 * ch.root_body, 3 * ch.root_body + 3))],
            dtype=np.intp)
        self._act_cols = [self.traj.active[ch.name] for ch in world.characters]  # live as long as the Trajectory
        self._sources = [sup.tick for sup in self.sups]  # the command source of each character
        self.status, self.reason = "ok", ""
        self.wall = 0.0
        self._tick = 0
        self._qi = 0
        self.done = False

    @property
    def t(self) -> float:
        return float(self.d.time)

    @property
    def step_time(self) -> float:
        """Wall time spent inside ``mj_step`` so far (s)."""
        return self.stepper.step_time

    def submit(self, text: str, character: str | None = None) -> TimedCommand:
        """Queue a command (``"sit"``, ``"c1: push 200 left"``) for the next control tick; returns it with
        the exact time at which it will act (so a saved session replays exactly)."""
        c = parse(f"{self.t!r} {text}", "console")
        if character is not None and c.character is None:
            c = dataclasses.replace(c, character=character)
        (c,) = _validate([c], self.world, self.pools, active=self.queue)
        self.queue.insert(self._qi, c)  # acts before any later scripted command
        self.queue[self._qi:] = sorted(self.queue[self._qi:], key=lambda x: x.t)
        return c

    def tick(self) -> bool:
        """One control tick; False when the run is over (duration reached or unstable)."""
        if self.done:
            return False
        clock = self._clock
        w0 = clock()
        d, world = self.d, self.world
        t = float(d.time)
        queue = self.queue
        while self._qi < len(queue) and queue[self._qi].t <= t + 1e-9:
            _dispatch(queue[self._qi], world, self.sups, self.perturb, self.sensors, self.log, t, self.audit)
            self._qi += 1
        ss = self.sensors.update()
        self.stepper.act(self._sources, ss, t)  # perturbations at t, then each supervisor's command
        self._active = active = self._active_indices()
        self._record(t, active)
        if self._tick == self.n_ticks:
            self.done = True
            self.wall += clock() - w0
            return False
        stable = self.stepper.advance(self._record_between)
        self._tick += 1
        if not stable:
            self.status, self.reason = "unstable", self.audit.unstable_reason
            self.done = True
        self.wall += clock() - w0
        return not self.done

    def _record(self, t: float, active: list[int]) -> None:
        """Append one trajectory sample: qpos, qvel and the COMs in one take, then the active controllers."""
        i = self.traj.sample(t, self._sample_flat, self._sample_idx)
        for act_col, a in zip(self._act_cols, active):
            act_col[i] = a

    def _record_between(self) -> None:
        """A trajectory sample between the tick's physics chunks."""
        self._record(self.loads.now, self._active)  # (d.time, as the loads audit read it after the chunk)

    def _active_indices(self) -> list[int]:
        """The active controller's pool index per character (looked up again only when it changed)."""
        out = []
        for k, (ch, sup) in enumerate(zip(self.world.characters, self.sups)):
            a = sup.active
            name = a.name
            key = self._active_key[k]
            if key[0] is not a or key[1] is not name:
                self._active_key[k] = key = (a, name, self.index[ch.name][name.split("/")[0]])
            out.append(key[2])
        return out

    def interrupt(self, signum: int) -> None:
        """Stop at the end of the current tick with ``status: "interrupted"`` (a signal handler's action)."""
        if self.status == "ok":
            self.status = "interrupted"
            self.reason = f"interrupted by {signal.Signals(signum).name}"
            self.signum = signum
        self.done = True

    def finish(self, video: bool = False) -> Run:
        """Summarise, write the record (if any) and return the ``Run``."""
        self.log.close()
        m, d, world, sups = self.m, self.d, self.world, self.sups
        sc, wall, step_time, traj = self.scenario, self.wall, self.loads.mj_step_s, self.traj
        ss = self.sensors.update() if self.status != "unstable" else self.sensors.sensors
        rep = self.audit.report(self.perturb.peak_force_n)
        loads = self.loads.report()
        summary = {
            "scenario": sc.name, "seed": self.seed, "status": self.status, "reason": self.reason,
            "sim_time": round(float(d.time), 4), "wall_time": round(wall, 4),
            "steps": int(round(float(d.time) / m.opt.timestep)),
            "speed": {"real_time_factor": round(float(d.time) / wall, 3) if wall > 0 else None,
                      "wall_over_mj_step": round(wall / step_time, 3) if step_time > 0 else None,
                      "control_dt_s": CONTROL_DT_S, "record_dt_s": RECORD_DT_S, "timestep_s": m.opt.timestep},
            "characters": {},
            "commands": [c.text() for c in self.queue],
            "learned_preconditions": self.learned,
            "learned_models": self.learned_models,
            "arbitration": self.arbitration,
            "floor": {"friction": world.floor_friction, "contact": world.floor_contact},
        }
        if self.status == "interrupted":
            summary["signal"] = signal.Signals(self.signum).name
        for ch, sup, s in zip(world.characters, sups, ss):
            summary["characters"][ch.name] = {
                "kind": ch.info.kind, "body": body_summary(ch.info), "sequence": sup.sequence, "final": s.as_dict(),
                "gave_up": sup.gave_up,  # None, or when and why the supervisor gave up (control.supervisor, rule 8)
                "audit": {**rep, "peak_torque_ratio": rep["peak_torque_ratio"][ch.name],
                          "max_total_perturbation_force_n": rep["max_total_perturbation_force_n"][ch.name],
                          "loads": loads[ch.name]},
            }
        if self.out_dir is None:
            result = Run(sc.name, self.seed, None, self.status, self.log.events, summary, traj.arrays(), world,
                         self.loads.series())
        else:
            traj.close()
            result = Run(sc.name, self.seed, self.out_dir, self.status, LazyEvents(self.out_dir / "events.jsonl"),
                         summary, LazyTrajectory(self.out_dir), world, self.loads.series())
            write_record(result, traj, world, video)
        return result


def run(scenario: str | Scenario, seed: int = 0, out: str | Path | None = None,
        commands: Iterable[str | TimedCommand] = (), video: bool = False, duration: float | None = None,
        write: bool = True, progress: bool = False, params: dict | None = None,
        learned: str | Path | None = None, handle_signals: bool = False, pool: Iterable[str] = (),
        arbitration: str = "score") -> Run:
    """Run a scenario and (unless ``write=False``) write its record. See ``stuntman.sim.record``.

    ``commands`` adds timed commands (strings like ``"2.0 sit"``) to the scenario's script; ``params`` are
    passed to a parametrised scenario (e.g. ``{"n": 8}`` for ``crowd``); ``learned`` names learned
    pre-condition models that refine the analytic pre-conditions (a bundle file, an imported bundle's name or
    a directory of model files: ``learn.online.resolve_learned``); ``pool``
    changes the scenario's controller pools (``["+crouch", "-fall"]``, see ``_pools``); ``arbitration``
    ``"success"`` ranks controllers that serve the same goal by their calibrated success probabilities from
    the ``learned`` models (``control.supervisor``; the default ``"score"`` is the paper's integer scores).
    Raises ``KeyError`` / ``CommandError`` / ``RunDirError`` on bad input, before simulating.
    ``handle_signals`` (main thread only): SIGINT and SIGTERM stop the run at the end of the current tick
    with ``status: "interrupted"`` and the record written (further signals are ignored while it is written).
    """
    session = Session(scenario, seed, out, commands, duration, write, params, learned, pool, arbitration)
    previous = {}
    if handle_signals:
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, lambda signum, frame: session.interrupt(signum))
    try:
        while session.tick():
            pass
    finally:
        result = session.finish(video)
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return result


def _dispatch(c: TimedCommand, world: World, sups, perturb: Perturbations, sensors: SensorSuite, log, t: float,
              audit: Audit):
    ci = [ch.name for ch in world.characters].index(c.character)
    if c.verb == "throw":
        m, d = world.model, world.data
        ball = next(i for i, p in enumerate(world.prop_configs) if p.kind == "ball")
        body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"ball{ball}")
        throw = throw_from_args(c.character, t, c.args)
        ch = world.characters[ci]
        p0, v0 = launch(m, d, body, d.xipos[ch.head_body].copy(), sensors.sensors[ci].heading, throw)
        jnt = m.body_jntadr[body]
        qa, da = m.jnt_qposadr[jnt], m.jnt_dofadr[jnt]
        audit.accept_declared_write(np.arange(qa, qa + 7), np.arange(da, da + 6))
        mujoco.mj_forward(m, d)
        log({"t": round(t, 4), "character": c.character, "event": "throw", "controller": sups[ci].active.name
             if sups[ci].active else None, "scores": None, "reason": throw.describe(),
             "ball_pos": [round(float(v), 3) for v in p0], "ball_vel": [round(float(v), 3) for v in v0]})
        return
    if c.verb == "push":
        planar = world.characters[ci].info.planar
        push = push_from_args(c.character, t, c.args, planar)
        heading = sensors.sensors[ci].heading
        perturb.add_push(push, heading)
        log({"t": round(t, 4), "character": c.character, "event": "push", "controller": sups[ci].active.name
             if sups[ci].active else None, "scores": None, "reason": push.describe(),
             "force_n": [round(float(v), 3) for v in push.force_world], "duration_s": push.duration_s})
    else:
        log({"t": round(t, 4), "character": c.character, "event": "command", "controller": c.verb,
             "scores": None, "reason": f"received {' '.join((c.verb,) + c.args)!r}"})
        sups[ci].command(c.verb, c.args)


os.environ.setdefault("MUJOCO_GL", "egl")
