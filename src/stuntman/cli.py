"""The ``stuntman`` command line. Thin: it parses arguments and calls the public API.

Exit codes: 0 success; 2 bad input (unknown scenario, controller, command, malformed file, existing
output directory); 3 the run went unstable (its record is kept).
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before anything imports mujoco

import json  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import List, Optional  # noqa: E402

import typer  # noqa: E402

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="stuntman: composable controllers for physics-based character animation.")

from stuntman.cli_common import EXIT_BAD_INPUT, EXIT_UNSTABLE  # noqa: E402,F401
from stuntman.cli_common import fail as _fail  # noqa: E402


@app.command("list")
def list_(as_json: bool = typer.Option(False, "--json", help="Machine-readable output.")) -> None:
    """List characters, controllers and scenarios."""
    from stuntman.characters import KINDS
    from stuntman.controllers import registry as creg
    from stuntman.scenarios import registry as sreg

    ctrls = creg.registry()
    scens = sreg.registry()
    data = {
        "characters": list(KINDS),
        "controllers": [{"name": n, "package": pkg, "characters": list(c.characters),
                         "summary": (c.__doc__ or "").strip().splitlines()[0] if c.__doc__ else ""}
                        for n, entries in sorted(ctrls.items()) for c, pkg in entries],
        "scenarios": [{"name": n, "package": pkg, "description": f().description}
                      for n, (f, pkg) in sorted(scens.items())],
    }
    if as_json:
        typer.echo(json.dumps(data, indent=2))
        return
    typer.echo("characters:")
    for k in data["characters"]:
        typer.echo(f"  {k}")
    typer.echo("controllers:")
    for c in data["controllers"]:
        typer.echo(f"  {c['name']:<14} [{c['package']}] ({', '.join(c['characters'])}) {c['summary']}")
    typer.echo("scenarios:")
    for s in data["scenarios"]:
        typer.echo(f"  {s['name']:<14} [{s['package']}] {s['description']}")


@app.command()
def run(
    scenario: str = typer.Argument(..., help="Scenario name (see `stuntman list`)."),
    seed: int = typer.Option(0, help="Seed: varies the initial posture and command times."),
    out: Optional[Path] = typer.Option(None, help="Run directory (must not exist or be empty). "
                                                  "Default: runs/<scenario>-seed<N>-<time>."),
    video: bool = typer.Option(False, "--video", help="Render video.mp4 from the record after simulating."),
    commands: Optional[Path] = typer.Option(None, "--commands", help="Timed command script (lines 'T CMD')."),
    command: Optional[List[str]] = typer.Option(None, "--command", help="A timed command, e.g. '2.0 sit'. Repeatable."),
    duration: Optional[float] = typer.Option(None, help="Override the scenario's duration (s)."),
    n: Optional[int] = typer.Option(None, "--n", help="Number of characters, for scenarios that take it (crowd)."),
    learned: Optional[Path] = typer.Option(None, "--learned", help="Directory of learned pre-condition models "
                                           "(<controller>-<kind>.skops, e.g. from `stuntman learn table1`)."),
    param: Optional[List[str]] = typer.Option(None, "--param", help="NAME=VALUE for a parametrised scenario "
                                              "(e.g. falls: direction=left). Repeatable."),
) -> None:
    """Run a scenario and write its record (events.jsonl, summary.json, trajectory.npz, model.xml,
    timeline.png, and video.mp4 with --video)."""
    import stuntman
    from stuntman.control.commands import CommandError, load_script, parse
    from stuntman.scenarios.runner import RunDirError

    try:
        cmds = list(load_script(commands)) if commands is not None else []
        cmds += [parse(c, "--command") for c in (command or [])]
        if duration is not None and duration <= 0:
            raise CommandError("--duration must be positive")
        params = {"n": n} if n is not None else {}
        for p in param or []:
            if "=" not in p:
                raise CommandError(f"--param {p!r} must look like NAME=VALUE")
            k, v = p.split("=", 1)
            params[k.strip()] = v.strip()
        r = stuntman.run(scenario, seed=seed, out=out, commands=cmds, video=video, duration=duration,
                         params=params or None, learned=learned)
    except (KeyError, CommandError, RunDirError, ValueError) as e:
        msg = e.args[0] if isinstance(e, KeyError) and e.args else str(e)
        _fail(str(msg))
        return
    s = r.summary
    shown = list(s["characters"].items())
    if len(shown) > 6:
        standing = sum(c["final"]["standing"] for _, c in shown)
        clean = all(c["audit"]["clean"] for _, c in shown)
        typer.echo(f"{len(shown)} characters: {standing} standing at the end; audit clean={clean}")
        shown = []
    for name, c in shown:
        a = c["audit"]
        typer.echo(f"{name}: {' -> '.join(c['sequence'])}; standing={c['final']['standing']}; "
                   f"audit clean={a['clean']} (peak torque {a['peak_torque_ratio']:.2f} of limit, "
                   f"external force {a['external_force_outside_perturbations']:g} N, state writes {a['state_writes']})")
    typer.echo(f"{s['sim_time']:.2f} s simulated in {s['wall_time']:.2f} s "
               f"({s['speed']['real_time_factor']}x real time); record in {r.out_dir}")
    if r.status != "ok":
        typer.echo(f"error: run went unstable at t={s['sim_time']:.3f} s: {s['reason']}; record kept in {r.out_dir}",
                   err=True)
        raise typer.Exit(EXIT_UNSTABLE)


@app.command()
def evaluate(
    controller: str = typer.Argument(..., help="Controller name, or 'all'."),
    trials: int = typer.Option(20, help="Perturbed episodes per controller and character."),
    seed: int = typer.Option(0, help="Seed of the episodes' SeedSequence."),
    character: Optional[str] = typer.Option(None, help="Character kind (default: every kind it supports)."),
    force_max: float = typer.Option(40.0, help="Perturbation: max pelvis force (N), random direction."),
    offset_max: float = typer.Option(0.03, help="Perturbation: max PD target offset per joint (rad)."),
    duration: float = typer.Option(0.3, help="Perturbation: duration (s) before hand-over."),
) -> None:
    """Success rate of controllers started from their nominal start after the paper's perturbation
    process (section 4.2.2), judged by their post-conditions, with the reasons for the failures."""
    from stuntman.characters import KINDS
    from stuntman.controllers import registry as creg
    from stuntman.learn.episode import PerturbationBounds
    from stuntman.learn.episode import evaluate as run_eval
    from stuntman.learn.episode import summarize

    reg = creg.registry()
    names = sorted(reg) if controller == "all" else [controller]
    for n in names:
        if n not in reg:
            _fail(f"unknown controller {n!r}; valid: all, {', '.join(sorted(reg))}")
    supported = {n: sorted({k for c, _ in reg[n] for k in c.characters}) for n in names}
    if character is not None and character not in KINDS:
        _fail(f"unknown character {character!r}; valid: {', '.join(KINDS)}")
    if trials <= 0 or force_max < 0 or offset_max < 0 or duration <= 0:
        _fail("--trials and --duration must be positive, --force-max and --offset-max non-negative")
    bounds = PerturbationBounds(force_max, duration, offset_max)
    typer.echo(f"perturbation: pelvis force U[0, {force_max:g}] N in a random direction for {duration:g} s, "
               f"PD target offsets U[-{offset_max:g}, {offset_max:g}] rad; {trials} trials, seed {seed}")
    typer.echo(f"{'controller':<16} {'character':<13} {'success':>8} {'rate':>6}  main failure")
    for n in names:
        for kind in ([character] if character else [k for k in KINDS if k in supported[n]]):
            if kind not in supported[n]:
                if controller == "all":
                    continue
                _fail(f"controller {n!r} does not support {kind!r}; it supports: {', '.join(supported[n])}")
            r = summarize(run_eval(n, kind, trials, seed, bounds))
            main = next(iter(r["failures"].items()), None)
            why = f"{main[1]}x {main[0]}" if main else "-"
            audit = "" if r["audit_clean"] else "  [AUDIT NOT CLEAN]"
            typer.echo(f"{n:<16} {kind:<13} {r['successes']:>3}/{r['trials']:<4} {100 * r['rate']:>5.0f}%  {why}{audit}")


@app.command()
def explain(
    run_dir: Path = typer.Argument(..., help="A run directory."),
    t: Optional[float] = typer.Option(None, "--t", help="Time (s): explain the arbitration nearest to it "
                                                        "(default: the last one)."),
    character: Optional[str] = typer.Option(None, help="Character (default: any)."),
) -> None:
    """Every controller's score and named conditions at an arbitration, and why the winner won."""
    from stuntman.explain import ExplainError, explain_text, nearest

    try:
        typer.echo(explain_text(nearest(run_dir, t, character)))
    except ExplainError as e:
        _fail(str(e))


def _register_extensions() -> None:
    """Commands that live in their own modules (kept out of this file so they can grow separately)."""
    from stuntman import cli_bundle, cli_learn, cli_play, cli_view

    cli_view.register(app)
    cli_play.register(app)
    cli_learn.register(app)
    cli_bundle.register(app)


_register_extensions()


def main() -> None:
    try:
        app()
    except KeyboardInterrupt:
        sys.exit(130)


if __name__ == "__main__":
    main()
