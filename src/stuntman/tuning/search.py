"""CMA-ES over a tuning spec (the ``cma`` package), episodes in parallel, resumable, writing a params file.

Objective (minimised)
    f = -success_rate + time_weight * mean_i(tau_i), over the candidate's ``episodes`` episodes, where an
    episode succeeds when the controller's post-conditions hold (``learn.episode.run_until_labelled``: its
    expected performance holds until then and it is within its ``eval_horizon_s``), and tau_i is the time
    from hand-over to the label as a fraction of ``eval_horizon_s`` (1 for a failure). So the success rate
    comes first; among equal rates the faster success wins. The score written is that of the best
    candidate evaluated (lowest f; the earliest among equals).

    Locomotion terms (a spec's ``speed_weight`` / ``drift_weight``, both 0 unless set): f also adds
    ``speed_weight * mean_i |d_i / T_i - speed_target_m_s|`` and ``drift_weight * mean_i |l_i|``, where
    (d_i, l_i) is the COM's (forward, left) displacement from hand-over to the label in the heading frame at
    hand-over (``Episode.travel_m``) and T_i the episode's duration: a gait tuned to walk at a speed
    without wandering sideways, over every episode (failures included, up to where they failed).

Starts
    All candidates of generation g see the same starts (common random numbers): episode i of generation g
    uses ``numpy.random.default_rng([seed, g, i])`` for the perturbation process (``learn.episode``).
    Bodies and floors: the spec's fixed ``body`` (default: the default body and floor), or with its
    ``vary`` distribution one drawn per episode from the body stream of ``SeedSequence([seed, g, i])``
    (``TuningSpec.episode_body``): the same for every candidate of the generation, reproducible per seed,
    independent of the perturbation draws. The provenance records the distribution and what was drawn.

Resuming
    After every generation the checkpoint (JSON: the spec, every candidate's normalised coordinates and
    scores) is replaced atomically. ``resume=True`` re-creates the CMA-ES object with the same seed and
    replays the recorded generations (ask, check the candidates equal the recorded ones bit for bit, tell
    the recorded scores); no episode is re-run and the search continues exactly as if never interrupted.
    CMA-ES draws its samples from its own ``numpy.random.RandomState(seed)``, so nothing else in the
    process can shift its stream. A resume may raise ``generations`` (extend the search); every other
    part of the spec, the population size and the start point must match the checkpoint's.

Budget
    Exactly ``generations`` generations of ``popsize`` candidates (CMA-ES's own stop tests, often
    triggered by a flat noisy success rate, are recorded in the provenance, not obeyed).
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import datetime
import json
import os
import shlex
import subprocess
import time
from pathlib import Path
from typing import Callable

import numpy as np

from stuntman.control.params import Params, params_path, write_params_file
from stuntman.learn.variation import BodyFloor
from stuntman.tuning.spec import SpecError, TuningSpec, get_path, set_path
from stuntman.tuning.spec import load as load_spec

CHECKPOINT_FORMAT = "stuntman-tune-checkpoint/1"


@dataclasses.dataclass
class Candidate:
    generation: int
    index: int
    x: list[float]  # normalised coordinates in [0, 1]
    f: float
    success_rate: float
    mean_time_s: float


@dataclasses.dataclass
class TuneResult:
    spec: TuningSpec
    best: Candidate
    params: Params
    generations: int
    evaluations: int  # episodes run over the whole search (resumed ones included)
    seconds: float  # wall time of this call
    stop: dict
    out: Path | None
    history: list[list[Candidate]]
    # (generation, candidate, episode) -> the body and floor that episode ran with, as its own record reports
    # it (``learn.episode.Episode``); the generations run in this call (not those replayed from a checkpoint)
    bodies: dict[tuple[int, int, int], BodyFloor] = dataclasses.field(default_factory=dict)


def _episode_task(controller: str, kind: str, params: Params, rng_key: tuple[int, int, int], bounds,
                  variant: str | None, body: dict | None = None, friction: float | None = None,
                  limits: dict | None = None) -> tuple[int, float, float, str, tuple[float, float], BodyFloor]:
    """One episode of ``controller`` with ``params`` on ``body`` (``CharacterConfig`` keywords) and a floor
    of ``friction`` (None: the defaults), under ``limits`` (``run_episode``'s ``torque_velocity`` and
    ``floor_contact``; None: the kinds' defaults); runs in a worker: (label, duration_s, horizon_s, reason, travel_m,
    the body and floor the episode reports)."""
    from stuntman.controllers import registry as creg
    from stuntman.learn.episode import run_episode

    e = run_episode(controller, kind, np.random.default_rng(list(rng_key)), bounds, variant, params=params,
                    body=body, floor_friction=friction, **(limits or {}))
    horizon = creg.get_class(controller, kind).eval_horizon_s
    return (e.label, e.t_end - e.t_handover, horizon, e.reason, e.travel_m,
            BodyFloor(e.height_m, e.mass_kg, e.sex, e.friction))


def candidate_params(spec: TuningSpec, base: Params, x) -> Params:
    p = base
    for f, xi in zip(spec.fields, x):
        v = f.to_value(xi)
        for path in (f.path, *f.also):  # a tied field takes the same value
            p = set_path(p, path, v)
    return p


def _score(spec: TuningSpec, results) -> tuple[float, float, float]:
    n = len(results)
    rate = sum(r[0] > 0 for r in results) / n
    tau = [min(1.0, r[1] / r[2]) if r[0] > 0 else 1.0 for r in results]
    f = -rate + spec.time_weight * float(np.mean(tau))
    if spec.speed_weight:
        speed_err = [abs(r[4][0] / max(r[1], 1e-3) - spec.speed_target_m_s) for r in results]
        f += spec.speed_weight * float(np.mean(speed_err))
    if spec.drift_weight:
        f += spec.drift_weight * float(np.mean([abs(r[4][1]) for r in results]))
    return f, rate, float(np.mean([r[1] for r in results]))


class _Runner:
    """Runs a generation's episodes in-process, on a process pool, or on Ray; results in task order."""

    def __init__(self, workers: int, ray: str | None):
        self.ray = None
        self.pool = None
        if ray is not None:
            try:
                import ray as ray_mod
            except ImportError:
                raise SpecError("--ray needs the 'ray' package (pip install 'ray[default]')") from None
            ray_mod.init(address=None if ray == "local" else ray, ignore_reinit_error=True, log_to_driver=False)
            self.ray = ray_mod
            self.remote = ray_mod.remote(_episode_task)
        elif workers > 1:
            self.pool = cf.ProcessPoolExecutor(max_workers=workers)

    def map(self, tasks: list[tuple]) -> list:
        if self.ray is not None:
            return self.ray.get([self.remote.remote(*t) for t in tasks])
        if self.pool is not None:
            return list(self.pool.map(_episode_task, *zip(*tasks), chunksize=max(1, len(tasks) // 32)))
        state = np.random.get_state()  # in-process episodes must not disturb anyone's global stream
        try:
            return [_episode_task(*t) for t in tasks]
        finally:
            np.random.set_state(state)

    def close(self):
        if self.pool is not None:
            self.pool.shutdown()


def _new_es(spec: TuningSpec, x0: list[float]):
    import cma

    opts = {"seed": spec.seed, "randn": np.random.RandomState(spec.seed).randn, "bounds": [0.0, 1.0],
            "popsize": spec.popsize, "verbose": -9, "verb_disp": 0, "verb_log": 0,
            "tolflatfitness": spec.generations + 1}
    return cma.CMAEvolutionStrategy(x0, spec.sigma0, opts)


def _write_checkpoint(path: Path, spec: TuningSpec, x0: list[float], history: list[list[Candidate]]) -> None:
    doc = {"format": CHECKPOINT_FORMAT, "spec": spec.to_dict(), "x0": x0,
           "generations": [[dataclasses.asdict(c) for c in gen] for gen in history]}
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(doc) + "\n")
    os.replace(tmp, path)


def _read_checkpoint(path: Path, spec: TuningSpec, x0: list[float]) -> list[list[Candidate]]:
    try:
        doc = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise SpecError(f"{path}: cannot read checkpoint: {e}") from None
    if doc.get("format") != CHECKPOINT_FORMAT:
        raise SpecError(f"{path}: not a stuntman tune checkpoint")
    mine, theirs = spec.to_dict(), doc.get("spec", {})
    diff = sorted(k for k in set(mine) | set(theirs) if mine.get(k) != theirs.get(k) and k != "budget")
    if diff or mine["budget"]["popsize"] != theirs.get("budget", {}).get("popsize") or doc.get("x0") != x0:
        raise SpecError(f"{path} was made by another search ({', '.join(diff) or 'popsize or start point'} "
                        "differ); resume with the same spec and params, or use another --checkpoint")
    return [[Candidate(**c) for c in gen] for gen in doc["generations"]]


def git_commit() -> str:
    """The git commit of the stuntman source tree (``-dirty`` if it has uncommitted changes)."""
    here = Path(__file__).resolve().parent
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True,
                             timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
                               capture_output=True, text=True, timeout=10).stdout.strip()
        return rev + ("-dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        import stuntman

        return f"unknown (not a git checkout; stuntman {stuntman.__version__})"


def command_line(spec: TuningSpec, spec_ref: str, out: Path | None, workers: int) -> str:
    """The ``stuntman tune`` command that reproduces this search."""
    parts = ["stuntman", "tune", spec.controller, "--spec", spec_ref, "--character", spec.character,
             "--generations", str(spec.generations), "--popsize", str(spec.popsize),
             "--episodes", str(spec.episodes), "--seed", str(spec.seed)]
    b = dict(spec.body)
    for k, opt in (("height_m", "--height"), ("mass_kg", "--mass"), ("sex", "--sex"), ("friction", "--friction")):
        if k in b:
            parts += [opt, str(b[k])]
    lim = dict(spec.limits)
    if "torque_velocity" in lim:
        parts.append("--torque-velocity" if lim["torque_velocity"] else "--no-torque-velocity")
    if "floor_contact" in lim:
        parts += ["--floor-contact", lim["floor_contact"]]
    if spec.vary is not None:
        v = spec.vary
        parts += ["--vary", "--height-range", f"{v.height_range_m[0]!r}-{v.height_range_m[1]!r}",
                  "--bmi-range", f"{v.bmi_range[0]!r}-{v.bmi_range[1]!r}",
                  "--friction-range", f"{v.friction_range[0]!r}-{v.friction_range[1]!r}", "--sexes", ",".join(v.sexes)]
    else:
        try:
            declared = load_spec(spec_ref).vary
        except SpecError:
            declared = None
        if declared is not None:  # the spec file draws bodies; this search did not
            parts.append("--no-vary")
    if out is not None:
        parts += ["--out", str(out)]
    return shlex.join(parts)


def tune(spec: TuningSpec, out: str | Path | None = None, checkpoint: str | Path | None = None,
         resume: bool = False, overwrite: bool = False, workers: int = 1, ray: str | None = None,
         on_generation: Callable[[int, list[Candidate], Candidate], None] | None = None,
         spec_ref: str | None = None, base: Params | None = None) -> TuneResult:
    """Run the search of ``spec``; write the best params to ``out`` (default: the controller's params
    file) with its provenance. ``checkpoint`` (default ``<out>.tune-checkpoint.json``) is replaced after
    every generation; an existing one is an error unless ``resume`` (continue it) is given.
    ``on_generation(g, candidates, best_so_far)`` sees every finished generation (progress display)."""
    from stuntman.controllers import registry as creg

    t_start = time.perf_counter()
    cls = creg.get_class(spec.controller, spec.character)
    out = Path(out) if out is not None else params_path(cls)
    if out.exists() and not overwrite:
        raise SpecError(f"{out} exists; choose another --out or pass --overwrite")
    checkpoint = Path(checkpoint) if checkpoint is not None else out.with_name(out.stem + ".tune-checkpoint.json")
    for path in (out, checkpoint):  # before any episode runs: both can be written (their folders made)
        _check_writable(path)
    base = base if base is not None else cls.default_params()
    x0 = [min(1.0, max(0.0, f.to_unit(get_path(base, f.path)))) for f in spec.fields]
    history: list[list[Candidate]] = []
    drawn: dict[tuple[int, int, int], BodyFloor] = {}
    if checkpoint.exists():
        if not resume:
            raise SpecError(f"checkpoint {checkpoint} exists; pass --resume to continue that search or "
                            "choose another --checkpoint")
        history = _read_checkpoint(checkpoint, spec, x0)
    es = _new_es(spec, x0)
    for gen in history:  # replay: the same asks, the recorded tells
        X = es.ask()
        if not all(list(map(float, xi)) == c.x for xi, c in zip(X, gen)) or len(X) != len(gen):
            raise SpecError(f"{checkpoint}: replaying generation {gen[0].generation} gave other candidates "
                            "(another cma version?); start a new search")
        es.tell(X, [c.f for c in gen])
    bounds = spec.perturbation_bounds()
    runner = _Runner(max(1, workers), ray)
    try:
        while len(history) < spec.generations:  # the budget, exactly (a noisy success rate is often flat)
            g = len(history)
            X = es.ask()
            cands = [candidate_params(spec, base, xi) for xi in X]
            bodies = [spec.episode_body(g, i) for i in range(spec.episodes)]  # common to the generation
            tasks = [(spec.controller, spec.character, p, (spec.seed, g, i), bounds, spec.episode_variant(i),
                      *bodies[i], spec.limit_kwargs()) for p in cands for i in range(spec.episodes)]
            res = runner.map(tasks)
            gen = []
            for k, xi in enumerate(X):
                mine = res[k * spec.episodes:(k + 1) * spec.episodes]
                f, rate, mt = _score(spec, mine)
                gen.append(Candidate(g, k, list(map(float, xi)), f, rate, mt))
                drawn.update({(g, k, i): r[5] for i, r in enumerate(mine)})
            es.tell(X, [c.f for c in gen])
            history.append(gen)
            _write_checkpoint(checkpoint, spec, x0, history)
            if on_generation is not None:
                on_generation(g, gen, _best(history))
    finally:
        runner.close()
    best = _best(history)
    params = candidate_params(spec, base, best.x)
    stop = {"generations": len(history), **{f"cma_{k}": str(v) for k, v in es.stop().items()}}
    result = TuneResult(spec, best, params, len(history), len(history) * spec.popsize * spec.episodes,
                        time.perf_counter() - t_start, stop, out, history, drawn)
    prov = provenance(result, spec_ref or spec.name, workers)
    write_params_file(out, spec.controller, params, prov, overwrite=overwrite)
    checkpoint.unlink(missing_ok=True)  # the params file now holds the result and its provenance
    return result


def _check_writable(path: Path) -> None:
    """Make ``path``'s folder (a plugin's ``params/`` folder may not exist yet), or raise ``SpecError``
    with one line where nothing can be written there."""
    from stuntman.outpaths import nearest_existing, pseudo_filesystem

    resolved = path.resolve()
    pseudo = pseudo_filesystem(resolved)
    where, why = nearest_existing(resolved.parent)
    if pseudo is not None or why is not None:
        raise SpecError(f"cannot write {path}: " + (f"{pseudo} is a pseudo filesystem" if pseudo else
                                                     f"{where} is {'a file' if why == 'file' else why}"))
    resolved.parent.mkdir(parents=True, exist_ok=True)


def _best(history: list[list[Candidate]]) -> Candidate:
    return min((c for gen in history for c in gen), key=lambda c: (c.f, c.generation, c.index))


def vary_provenance(s: TuningSpec, generations: int) -> dict:
    """The body-and-floor distribution of a search and a summary of what it drew (one body per generation
    and episode index, shared by the generation's candidates)."""
    drawn = [s.episode_body(g, i) for g in range(generations) for i in range(s.episodes)]
    h = [b["height_m"] for b, _ in drawn]
    m = [b["mass_kg"] for b, _ in drawn]
    mu = [f for _, f in drawn]
    return {**s.vary.as_dict(),
            "sampling": "uniform height, BMI and friction, sex uniform over sexes; episode i of generation g from "
                        "learn.variation.body_stream(numpy.random.SeedSequence([seed, g, i])), common to the "
                        "generation's candidates",
            "drawn": {"bodies": len(drawn), "height_m": [min(h), max(h)], "mass_kg": [min(m), max(m)],
                      "friction": [min(mu), max(mu)],
                      "sexes": {x: sum(b["sex"] == x for b, _ in drawn) for x in s.vary.sexes}}}


def provenance(r: TuneResult, spec_ref: str, workers: int) -> dict:
    s = r.spec
    return {
        "command": command_line(s, spec_ref, r.out, workers),
        "git_commit": git_commit(),
        "objective": {"minimise": "-success_rate + time_weight * mean(time to label / eval_horizon_s; 1 for a failure)"
                                  + (" + speed_weight * mean|forward COM travel / duration - speed_target_m_s|"
                                     if s.speed_weight else "")
                                  + (" + drift_weight * mean|sideways COM travel|" if s.drift_weight else ""),
                      "success": "post-conditions hold within eval_horizon_s (learn.episode.run_until_labelled)",
                      **s.objective()},
        "distribution": {"character": s.character,
                         "start": ([v or "nominal_start" for v in s.variant] if isinstance(s.variant, tuple)
                                   else s.variant or "nominal_start"),
                         "perturbation_bounds": dataclasses.asdict(s.perturbation_bounds()),
                         "episodes_per_candidate": s.episodes,
                         "body": dict(s.body) or ("drawn per episode (vary)" if s.vary is not None else "nominal body"),
                         **({"vary": vary_provenance(s, r.generations)} if s.vary is not None else {})},
        "seeds": {"cma": s.seed, "episodes": "numpy.random.default_rng([seed, generation, episode])"},
        "budget": {"generations": r.generations, "popsize": s.popsize, "episodes": r.evaluations,
                   "optimiser": "cma.CMAEvolutionStrategy", "sigma0": s.sigma0},
        "score": {"objective": r.best.f, "success_rate": r.best.success_rate, "mean_time_s": r.best.mean_time_s,
                  "generation": r.best.generation, "candidate": r.best.index, "stop": r.stop},
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "spec": s.to_dict(),
        "tuned": {f.path: get_path(r.params, f.path) for f in s.fields},
    }
