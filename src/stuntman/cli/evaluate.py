"""``stuntman evaluate``: success rates from the paper's perturbation process."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from stuntman.cli import body_options, vary_options
from stuntman.cli.common import fail as _fail
from stuntman.controllers.learned.policy_file import PolicyFileError


def register(app: typer.Typer) -> None:
    @app.command()
    def evaluate(
        controller: str = typer.Argument(..., help="Controller name, or 'all'."),
        trials: int = typer.Option(20, help="Perturbed episodes per controller and character."),
        seed: int = typer.Option(0, help="Seed of the episodes' SeedSequence."),
        character: Optional[str] = typer.Option(None, help="Character kind (default: every kind it supports)."),
        force_max: float = typer.Option(40.0, help="Perturbation: max pelvis force (N), random direction."),
        offset_max: float = typer.Option(0.03, help="Perturbation: max PD target offset per joint (rad)."),
        duration: float = typer.Option(0.3, help="Perturbation: duration (s) before hand-over."),
        height: Optional[float] = body_options.HEIGHT,
        mass: Optional[float] = body_options.MASS,
        sex: Optional[str] = body_options.SEX,
        torque_velocity: Optional[bool] = body_options.TORQUE_VELOCITY,
        floor_contact: Optional[str] = body_options.FLOOR_CONTACT,
        vary: bool = vary_options.VARY,
        height_range: Optional[str] = vary_options.HEIGHT_RANGE,
        bmi_range: Optional[str] = vary_options.BMI_RANGE,
        friction_range: Optional[str] = vary_options.FRICTION_RANGE,
        sexes: Optional[str] = vary_options.SEXES,
        vary_spec: Optional[Path] = vary_options.VARY_SPEC,
    ) -> None:
        """Success rate of controllers started from their nominal start after the paper's perturbation
        process (section 4.2.2), judged by their post-conditions, with the reasons for the failures."""
        from stuntman.characters import KINDS
        from stuntman.controllers import registry as creg
        from stuntman.learn.episode import PerturbationBounds
        from stuntman.learn.episode import evaluate as run_eval
        from stuntman.learn.binning import bin_outcomes, table_lines
        from stuntman.learn.episode import summarize

        reg = creg.registry()
        names = sorted(reg) if controller == "all" else [controller]
        for n in names:
            if n not in reg:
                _fail(creg.unknown("controller", n, ["all", *reg]))
        supported = {n: sorted({k for c, _ in reg[n] for k in c.characters}) for n in names}
        if character is not None and character not in KINDS:
            _fail(creg.unknown("character", character, KINDS))
        if trials <= 0 or force_max < 0 or offset_max < 0 or duration <= 0:
            _fail("--trials and --duration must be positive, --force-max and --offset-max non-negative")
        bounds = PerturbationBounds(force_max, duration, offset_max)
        try:
            body = body_options.character_kwargs(height, mass, sex)
            lim = body_options.limits(torque_velocity, floor_contact)
            dist = vary_options.distribution(vary, height_range, bmi_range, friction_range, sexes, vary_spec)
        except ValueError as e:
            _fail(str(e))
        if dist is not None and body:
            _fail("--vary draws the body; it cannot be combined with --height, --mass or --sex")
        typer.echo(f"perturbation: pelvis force U[0, {force_max:g}] N in a random direction for {duration:g} s, "
                   f"PD target offsets U[-{offset_max:g}, {offset_max:g}] rad; {trials} trials, seed {seed}")
        if dist is not None:
            typer.echo(f"bodies and floors drawn per trial: {dist.describe()}")
        if lim:
            typer.echo("limits: " + ", ".join(f"{k}={v}" for k, v in lim.items()))
        typer.echo(f"{'controller':<16} {'character':<13} {'success':>8} {'rate':>6}  main failure")
        for n in names:
            for kind in ([character] if character else [k for k in KINDS if k in supported[n]]):
                if kind not in supported[n]:
                    if controller == "all":
                        continue
                    _fail(f"controller {n!r} does not support {kind!r}; it supports: {', '.join(supported[n])}")
                try:
                    episodes = run_eval(n, kind, trials, seed, bounds, body=body or None, vary=dist, **lim)
                except PolicyFileError as e:  # a learned controller whose policy file cannot be used (one line)
                    _fail(str(e))
                r = summarize(episodes)
                main = next(iter(r["failures"].items()), None)
                why = f"{main[1]}x {main[0]}" if main else "-"
                audit = "" if r["audit_clean"] else "  [AUDIT NOT CLEAN]"
                typer.echo(f"{n:<16} {kind:<13} {r['successes']:>3}/{r['trials']:<4} {100 * r['rate']:>5.0f}%  {why}{audit}")
                if dist is not None:
                    for line in table_lines(bin_outcomes(episodes, dist)):
                        typer.echo(line)
