"""``stuntman run``: run a scenario and write its record."""

from __future__ import annotations

import json
from pathlib import Path
from typing import List, Optional

import typer

from stuntman.cli import body_options
from stuntman.cli.common import EXIT_UNSTABLE
from stuntman.cli.common import fail as _fail


def register(app: typer.Typer) -> None:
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
        height: Optional[float] = body_options.HEIGHT,
        mass: Optional[float] = body_options.MASS,
        sex: Optional[str] = body_options.SEX,
        friction: Optional[float] = body_options.FRICTION,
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
            params.update(body_options.overrides(height, mass, sex, friction))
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
            over = a.get("loads", {}).get("exceedances", [])
            if over:
                typer.echo(f"{name}: loads over tolerance: " + "; ".join(
                    f"{e['load']} at {e['where']} {e['value']:g} {e['unit']} (limit {e['limit']:g}, t={e['t']:.2f} s)"
                    for e in over))
        typer.echo(f"{s['sim_time']:.2f} s simulated in {s['wall_time']:.2f} s "
                   f"({s['speed']['real_time_factor']}x real time); record in {r.out_dir}")
        if r.status != "ok":
            typer.echo(f"error: run went unstable at t={s['sim_time']:.3f} s: {s['reason']}; record kept in {r.out_dir}",
                       err=True)
            raise typer.Exit(EXIT_UNSTABLE)
