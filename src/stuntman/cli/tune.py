"""``stuntman tune``: CMA-ES over a controller's tuning spec; writes a params file with its provenance."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Optional

import typer

from stuntman.cli import body_options, vary_options
from stuntman.cli.common import fail as _fail

VARY = typer.Option(None, "--vary/--no-vary", help="Draw each episode's body and floor from a distribution: "
                    "the spec's vary block, else the defaults (height 1.55-1.95 m, BMI 18.5-30, both sexes, "
                    "friction 0.6-1.2), parts replaced by the range options; --no-vary: one fixed body, "
                    "ignoring the spec's vary block.")


def tune_cmd(
    controller: str = typer.Argument(..., help="Controller to tune (it must declare a params dataclass)."),
    spec: Optional[str] = typer.Option(None, help="Tuning spec: a name in stuntman/tuning/specs or a .json path "
                                                  "(default: the only spec for this controller)."),
    character: Optional[str] = typer.Option(None, help="Character kind (default: the spec's)."),
    generations: Optional[int] = typer.Option(None, help="Override: CMA-ES generations."),
    popsize: Optional[int] = typer.Option(None, help="Override: candidates per generation."),
    episodes: Optional[int] = typer.Option(None, help="Override: episodes per candidate."),
    seed: Optional[int] = typer.Option(None, help="Override: the search's seed."),
    out: Optional[Path] = typer.Option(None, help="Params file to write (default: the controller's params file "
                                                  "beside the controllers)."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace an existing params file."),
    checkpoint: Optional[Path] = typer.Option(None, help="Checkpoint file (default: <out>.tune-checkpoint.json)."),
    resume: bool = typer.Option(False, "--resume", help="Continue the search in an existing checkpoint."),
    workers: Optional[int] = typer.Option(None, help="Local worker processes (default: all cores)."),
    ray: Optional[str] = typer.Option(None, "--ray", help="Run episodes on Ray: 'auto', 'local' or a cluster address."),
    height: Optional[float] = body_options.HEIGHT,
    mass: Optional[float] = body_options.MASS,
    sex: Optional[str] = body_options.SEX,
    friction: Optional[float] = body_options.FRICTION,
    torque_velocity: Optional[bool] = body_options.TORQUE_VELOCITY,
    floor_contact: Optional[str] = body_options.FLOOR_CONTACT,
    vary: Optional[bool] = VARY,
    height_range: Optional[str] = vary_options.HEIGHT_RANGE,
    bmi_range: Optional[str] = vary_options.BMI_RANGE,
    friction_range: Optional[str] = vary_options.FRICTION_RANGE,
    sexes: Optional[str] = vary_options.SEXES,
    vary_spec: Optional[Path] = vary_options.VARY_SPEC,
) -> None:
    """Tune a controller's params by CMA-ES over its tuning spec's distribution of perturbed starts (and of
    bodies and floors: the spec's ``body``/``vary``, or --height/--mass/--sex/--friction, --vary; the human
    limits: the spec's ``limits``, or --torque-velocity/--no-torque-velocity, --floor-contact)."""
    from stuntman.controllers import registry as creg
    from stuntman.tuning import SpecError, load_spec, spec_names, specs_for, tune

    if controller not in creg.names():
        _fail(f"unknown controller {controller!r}; valid: {', '.join(creg.names())}")
    if spec is None:
        mine = specs_for(controller)
        if len(mine) != 1:
            _fail(f"controller {controller!r} has {'no' if not mine else 'several'} tuning specs; pass --spec "
                  f"(valid: {', '.join(mine or spec_names()) or 'none'})")
        spec = mine[0]
    try:
        s = load_spec(spec)
        if s.controller != controller:
            _fail(f"spec {spec!r} tunes {s.controller!r}, not {controller!r}; valid for {controller}: "
                  f"{', '.join(specs_for(controller)) or 'none'}")
        s = s.with_overrides(character=character, generations=generations, popsize=popsize, episodes=episodes,
                             seed=seed)
        s = _body_and_floor(s, height, mass, sex, friction, vary,
                            (height_range, bmi_range, friction_range, sexes, vary_spec))
        s = s.with_limits(**body_options.limits(torque_velocity, floor_contact))
    except (SpecError, ValueError) as e:
        _fail(str(e))
        return
    n_workers = max(1, workers or (os.cpu_count() or 1))

    if s.vary is not None:
        typer.echo(f"bodies and floors drawn per episode: {s.vary.describe()}", err=True)

    def show(g, cands, best):
        top = min(cands, key=lambda c: c.f)
        typer.echo(f"generation {g + 1}/{s.generations}: best of generation f={top.f:.4f} "
                   f"(success {top.success_rate:.0%}); best so far f={best.f:.4f} (success {best.success_rate:.0%})",
                   err=True)

    try:
        r = tune(s, out=out, checkpoint=checkpoint, resume=resume, overwrite=overwrite, workers=n_workers, ray=ray,
                 on_generation=show, spec_ref=spec)
    except SpecError as e:
        _fail(str(e))
        return
    typer.echo(f"{r.out}: success {r.best.success_rate:.0%}, objective {r.best.f:.4f} after {r.generations} "
               f"generations ({r.evaluations} episodes; {r.seconds:.1f} s on {n_workers} worker(s))")


def _body_and_floor(s, height, mass, sex, friction, vary, ranges):
    """The spec with the command line's body and floor: ``--vary`` (the spec's vary block, else the default
    ranges, with the given range options replacing parts; or ``--vary-spec``) or ``--no-vary``; a fixed body
    (``--height``/``--mass``/``--sex``/``--friction``, over the spec's ``body``) only where nothing is drawn.
    ``ValueError``/``SpecError`` with one line on a conflict or a bad range."""
    drawing = vary is True or (vary is None and s.vary is not None)
    fixed = [o for o, v in (("--height", height), ("--mass", mass), ("--sex", sex), ("--friction", friction))
             if v is not None]
    if not drawing:
        if vary is False and any(r is not None for r in ranges):
            raise ValueError("the range options (--height-range, --bmi-range, --friction-range, --sexes, "
                             "--vary-spec) need --vary, not --no-vary")
        vary_options.distribution(False, *ranges)  # a range option without --vary: the same error as evaluate's
        return s.with_vary(None).with_body(height, mass, sex, friction)
    if fixed:
        source = "--vary" if vary else "the spec's vary block"
        raise ValueError(f"{fixed[0]}: the body and floor are drawn from {source}; pass --no-vary to tune one "
                         "fixed body and floor")
    return s.with_vary(vary_options.distribution(True, *ranges, base=s.vary))


def register(app: typer.Typer) -> None:
    app.command("tune")(tune_cmd)
