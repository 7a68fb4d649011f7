"""``stuntman tune``: CMA-ES over a controller's tuning spec; writes a params file with its provenance."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Optional

import typer

from stuntman.cli.common import fail as _fail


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
) -> None:
    """Tune a controller's params by CMA-ES over its tuning spec's distribution of perturbed starts."""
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
    except SpecError as e:
        _fail(str(e))
        return
    n_workers = max(1, workers or (os.cpu_count() or 1))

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


def register(app: typer.Typer) -> None:
    app.command("tune")(tune_cmd)
