"""Runs a scenario: the control loop of Fig. 2, once per control tick of ``CONTROL_DT_S``.

    world --(SensorSuite.update)--> sensors --(Supervisor.tick)--> active controller.step --> Command
          --(ActuatorBank.apply)--> actuators --(mj_step, 2 chunks of RECORD_DT_S)--> world
          --> record (after each chunk) + audit (around the tick's steps)

Timed commands and perturbations are dispatched at the start of the tick whose time reaches them. The
record is written as the run goes (events) and at the end (summary, trajectory, model, timeline, video);
an unstable run stops cleanly, keeps what it recorded and reports ``status: "unstable"``.
"""

from __future__ import annotations

import dataclasses
import datetime
import math
import os
import time
from pathlib import Path
from typing import Iterable

import mujoco
import numpy as np

from stuntman.characters.body import body_summary
from stuntman.control.actuation import ActuatorBank
from stuntman.control.commands import PERTURBATION_VERBS, CommandError, TimedCommand, parse
from stuntman.control.supervisor import Supervisor
from stuntman.controllers import registry as controller_registry
from stuntman.scenarios import overrides as scenario_overrides
from stuntman.scenarios import registry as scenario_registry
from stuntman.scenarios.base import Scenario
from stuntman.sim.audit import Audit
from stuntman.sim.loads import Loads
from stuntman.sim.perturb import DEFAULT_PUSH_DURATION_S, Perturbations, Push, Throw, launch, parse_direction
from stuntman.sim.record import EventLog, Trajectory, write_json
from stuntman.sim.sensors import SensorSuite
from stuntman.sim.world import World

CONTROL_DT_S = 0.02  # supervisor + controllers at 50 Hz; the PD servos run at the 500 Hz physics rate
RECORD_DT_S = 0.01  # trajectory samples at 100 Hz (two per control tick)
RUNS_DIR = Path("runs")


class RunDirError(ValueError):
    pass


@dataclasses.dataclass
class Run:
    """The result of a run, with the same data as its run directory."""

    scenario: str
    seed: int
    out_dir: Path | None
    status: str  # "ok" or "unstable"
    events: list[dict]
    summary: dict
    trajectory: dict[str, np.ndarray]
    world: World
    loads: dict[str, np.ndarray] | None = None  # the loads audit's time series (sim.loads; loads.npz)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def sequence(self, character: str | None = None) -> list[str]:
        c = character or next(iter(self.summary["characters"]))
        return self.summary["characters"][c]["sequence"]


def _prepare_out(out: str | Path | None, scenario: str, seed: int) -> Path:
    if out is None:
        stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S-%f")
        path = RUNS_DIR / f"{scenario}-seed{seed}-{stamp}"
    else:
        path = Path(out)
        if path.exists() and (not path.is_dir() or any(path.iterdir())):
            raise RunDirError(f"output directory {str(path)!r} exists and is not empty; choose another --out "
                              "(runs are never overwritten)")
    path.mkdir(parents=True, exist_ok=True)
    return path


def _pools(sc: Scenario, world: World) -> dict[str, list]:
    pools = {}
    for ch in world.characters:
        names = sc.pools.get(ch.name) or controller_registry.names(ch.info.kind)
        pools[ch.name] = [controller_registry.make(n, ch.info) for n in names]
    return pools


def _validate(cmds: list[TimedCommand], world: World, pools: dict[str, list]) -> list[TimedCommand]:
    out = []
    first = world.characters[0].name
    for c in cmds:
        who = c.character or first
        if who not in pools:
            raise CommandError(f"unknown character {who!r} in command {c.text()!r}; valid: {', '.join(pools)}")
        valid = [x.name for x in pools[who]]
        valid += [w for x in pools[who] for w in x.accepts if w not in valid] + list(PERTURBATION_VERBS)
        if c.verb not in valid:
            raise CommandError(f"unknown command {c.verb!r} in {c.text()!r}; valid: {', '.join(valid)}")
        if c.verb == "throw":
            if not any(p.kind == "ball" for p in world.prop_configs):
                raise CommandError(f"'throw' in {c.text()!r} needs a ball in the scene; this scenario has props: "
                                   f"{', '.join(p.kind for p in world.prop_configs) or 'none'}")
            try:
                if not 1 <= len(c.args) <= 3:
                    raise ValueError("expected 'throw SPEED_MPS [DISTANCE_M [HEIGHT_OFFSET_M]]'")
                [float(a) for a in c.args]
            except ValueError as e:
                raise CommandError(f"malformed throw {c.text()!r}: {e}") from None
        if c.verb == "push":
            planar = world.character(who).info.planar
            if len(c.args) not in (2, 3):
                raise CommandError(f"malformed push {c.text()!r}: expected 'push MAGNITUDE_N DIRECTION [DURATION_S]'")
            try:
                float(c.args[0])
                if len(c.args) == 3:
                    float(c.args[2])
                parse_direction(c.args[1], planar)
            except ValueError as e:
                raise CommandError(f"malformed push {c.text()!r}: {e}") from None
        out.append(dataclasses.replace(c, character=who))
    return sorted(out, key=lambda c: c.t)


class Session:
    """A run in progress: set up from a scenario, advanced one control tick at a time, finished into a
    ``Run`` (and its record). ``run()`` drives it to the end; ``stuntman play`` drives it in real time and
    feeds it typed commands with ``submit``."""

    def __init__(self, scenario: str | Scenario, seed: int = 0, out: str | Path | None = None,
                 commands: Iterable[str | TimedCommand] = (), duration: float | None = None, write: bool = True,
                 params: dict | None = None, learned: str | Path | None = None):
        over, params = scenario_overrides.split(params)  # height, mass, sex, friction: every scenario takes them
        sc = scenario_registry.get(scenario, **params) if isinstance(scenario, str) else scenario
        scenario_overrides.apply(sc, over)
        self.scenario, self.seed = sc, seed
        rng = np.random.default_rng(seed)
        for cfg in sc.characters:
            cfg.joint_noise_rad = sc.joint_noise_rad
        self.world = world = World(sc.characters, sc.props, sc.floor_friction, sc.floor_contact)
        self.pools = pools = _pools(sc, world)
        self.learned: dict[str, list[str]] = {}
        if learned is not None:
            from stuntman.learn.online import attach_learned

            if not Path(learned).is_dir():
                raise RunDirError(f"--learned {str(learned)!r} is not a directory of model files")
            for ch in world.characters:
                self.learned[ch.name] = attach_learned(pools[ch.name], ch.info, learned)
        jitter = float(rng.uniform(0.0, sc.command_jitter_s)) if sc.command_jitter_s > 0 else 0.0
        script = [parse(line, f"{sc.name} script") for line in sc.script]
        script = [dataclasses.replace(c, t=c.t + jitter) for c in script]
        extra = [c if isinstance(c, TimedCommand) else parse(c, "--command") for c in commands]
        self.queue = _validate(script + extra, world, pools)
        self.out_dir = _prepare_out(out, sc.name, seed) if write else None

        world.reset(rng)
        m, d = self.m, self.d = world.model, world.data
        self.log = EventLog(self.out_dir / "events.jsonl" if self.out_dir else None)
        self.sensors = SensorSuite(world)
        self.sups = [Supervisor(ch.name, pools[ch.name], sc.fallback, self.log) for ch in world.characters]
        self.banks = [ActuatorBank(m, d, ch) for ch in world.characters]
        self.perturb = Perturbations(world)
        self.steps_per_chunk = max(1, int(round(RECORD_DT_S / m.opt.timestep)))
        self.chunks_per_tick = max(1, int(round(CONTROL_DT_S / RECORD_DT_S)))
        self.duration = float(duration if duration is not None else sc.duration_s)
        self.n_ticks = int(math.ceil(self.duration / (self.steps_per_chunk * self.chunks_per_tick * m.opt.timestep)
                                     - 1e-9))
        names = {ch.name: [c.name for c in pools[ch.name]] for ch in world.characters}
        self.index = {ch.name: {n: i for i, n in enumerate(names[ch.name])} for ch in world.characters}
        self.traj = Trajectory(m.nq, m.nv, self.n_ticks * self.chunks_per_tick + 1,
                               [ch.name for ch in world.characters], names)
        self.sensors.update()
        self.audit = Audit(world)
        self.loads = Loads(world, self.n_ticks * self.chunks_per_tick, self.steps_per_chunk)  # steps the physics
        self.status, self.reason = "ok", ""
        self.step_time = 0.0
        self.wall = 0.0
        self._tick = 0
        self._qi = 0
        self.done = False

    @property
    def t(self) -> float:
        return float(self.d.time)

    def submit(self, text: str, character: str | None = None) -> TimedCommand:
        """Queue a command (``"sit"``, ``"c1: push 200 left"``) for the next control tick; returns it with
        the exact time at which it will act (so a saved session replays exactly)."""
        c = parse(f"{self.t!r} {text}", "console")
        if character is not None and c.character is None:
            c = dataclasses.replace(c, character=character)
        (c,) = _validate([c], self.world, self.pools)
        self.queue.insert(self._qi, c)  # acts before any later scripted command
        self.queue[self._qi:] = sorted(self.queue[self._qi:], key=lambda x: x.t)
        return c

    def tick(self) -> bool:
        """One control tick; False when the run is over (duration reached or unstable)."""
        if self.done:
            return False
        w0 = time.perf_counter()
        m, d, world = self.m, self.d, self.world
        t = float(d.time)
        queue = self.queue
        while self._qi < len(queue) and queue[self._qi].t <= t + 1e-9:
            _dispatch(queue[self._qi], world, self.sups, self.perturb, self.sensors, self.log, t, self.audit)
            self._qi += 1
        self.perturb.apply(t)
        ss = self.sensors.update()
        for sup, bank, s in zip(self.sups, self.banks, ss):
            bank.apply(sup.tick(s))
        active = [self.index[ch.name][sup.active.name.split("/")[0]] for ch, sup in zip(world.characters, self.sups)]
        _record(self.traj, t, d, world, ss, active)
        if self._tick == self.n_ticks:
            self.done = True
            self.wall += time.perf_counter() - w0
            return False
        self.audit.before_step(self.perturb.expected)
        for k in range(self.chunks_per_tick):
            t0 = time.perf_counter()
            self.loads.step(self.steps_per_chunk)  # mj_step, at the physics rate one by one during impacts
            self.step_time += time.perf_counter() - t0
            if k < self.chunks_per_tick - 1:
                _record(self.traj, float(d.time), d, world, None, active)
        self._tick += 1
        if not self.audit.after_step():
            self.status, self.reason = "unstable", self.audit.unstable_reason
            self.done = True
        self.wall += time.perf_counter() - w0
        return not self.done

    def finish(self, video: bool = False) -> Run:
        """Summarise, write the record (if any) and return the ``Run``."""
        self.log.close()
        m, d, world, sups = self.m, self.d, self.world, self.sups
        sc, wall, step_time, traj = self.scenario, self.wall, self.loads.mj_step_s, self.traj
        ss = self.sensors.update() if self.status == "ok" else self.sensors.sensors
        rep = self.audit.report()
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
            "floor": {"friction": world.floor_friction, "contact": world.floor_contact},
        }
        for ch, sup, s in zip(world.characters, sups, ss):
            summary["characters"][ch.name] = {
                "kind": ch.info.kind, "body": body_summary(ch.info), "sequence": sup.sequence, "final": s.as_dict(),
                "audit": {**rep, "peak_torque_ratio": rep["peak_torque_ratio"][ch.name], "loads": loads[ch.name]},
            }
        for ch, sup in zip(world.characters, sups):
            traj.scores[ch.name] = (np.array(sup.score_times), np.array(sup.score_history, dtype=np.int16))
        result = Run(sc.name, self.seed, self.out_dir, self.status, self.log.events, summary, traj.arrays(), world,
                     self.loads.series())
        if self.out_dir is not None:
            _write(result, traj, world, video)
        return result


def run(scenario: str | Scenario, seed: int = 0, out: str | Path | None = None,
        commands: Iterable[str | TimedCommand] = (), video: bool = False, duration: float | None = None,
        write: bool = True, progress: bool = False, params: dict | None = None,
        learned: str | Path | None = None) -> Run:
    """Run a scenario and (unless ``write=False``) write its record. See ``stuntman.sim.record``.

    ``commands`` adds timed commands (strings like ``"2.0 sit"``) to the scenario's script; ``params`` are
    passed to a parametrised scenario (e.g. ``{"n": 8}`` for ``crowd``); ``learned`` is a directory of
    pre-condition models (``<controller>-<kind>.skops``) that refine the analytic pre-conditions.
    Raises ``KeyError`` / ``CommandError`` / ``RunDirError`` on bad input, before simulating.
    """
    session = Session(scenario, seed, out, commands, duration, write, params, learned)
    try:
        while session.tick():
            pass
    finally:
        result = session.finish(video)
    return result


def _record(traj: Trajectory, t: float, d, world: World, ss, active: list[int]) -> None:
    """Append one trajectory sample (COMs from the sensors on control ticks, from MuJoCo in between)."""
    i = traj.append(t, d.qpos, d.qvel)
    if i < 0:
        return
    for j, ch in enumerate(world.characters):
        traj.active[ch.name][i] = active[j]
        traj.com[ch.name][i] = ss[j].com if ss is not None else d.subtree_com[ch.root_body]


def _dispatch(c: TimedCommand, world: World, sups, perturb: Perturbations, sensors: SensorSuite, log, t: float,
              audit: Audit):
    ci = [ch.name for ch in world.characters].index(c.character)
    if c.verb == "throw":
        m, d = world.model, world.data
        ball = next(i for i, p in enumerate(world.prop_configs) if p.kind == "ball")
        body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"ball{ball}")
        args = [float(a) for a in c.args]
        throw = Throw(c.character, t, *args)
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
        push = Push(c.character, t, float(c.args[0]), parse_direction(c.args[1], planar),
                    float(c.args[2]) if len(c.args) == 3 else DEFAULT_PUSH_DURATION_S)
        heading = sensors.sensors[ci].heading
        perturb.add_push(push, heading)
        log({"t": round(t, 4), "character": c.character, "event": "push", "controller": sups[ci].active.name
             if sups[ci].active else None, "scores": None, "reason": push.describe(),
             "force_n": [round(float(v), 3) for v in push.force_world], "duration_s": push.duration_s})
    else:
        log({"t": round(t, 4), "character": c.character, "event": "command", "controller": c.verb,
             "scores": None, "reason": f"received {' '.join((c.verb,) + c.args)!r}"})
        sups[ci].command(c.verb, c.args)


def _write(result: Run, traj: Trajectory, world: World, video: bool) -> None:
    from stuntman.render import controller_segments, plot_timeline

    out = result.out_dir
    traj.save(out / "trajectory.npz")
    (out / "model.xml").write_text(world.to_xml())
    write_json(out / "summary.json", result.summary)
    sim_time = result.summary["sim_time"]
    segs = controller_segments(result.events, sim_time)
    plot_timeline(segs, result.events, sim_time, out / "timeline.png")
    from stuntman.render.plots import write_run_plots

    write_run_plots(out)
    if result.loads is not None:
        from stuntman.render.loads_plot import plot_loads

        np.savez_compressed(out / "loads.npz", **result.loads)
        plot_loads(result.loads, result.summary, out / "loads.png")
    if video:
        from stuntman.render import render_video

        track = [ch.root_body for ch in world.characters]
        info = render_video(world.model, traj.time[:traj.n], traj.qpos[:traj.n], out / "video.mp4",
                            captions=segs, track_bodies=track)
        result.summary["video"] = {"frames": info["frames"], "fps_render": round(info["fps_render"], 1)}
        write_json(out / "summary.json", result.summary)


os.environ.setdefault("MUJOCO_GL", "egl")
