"""``stuntman run``: run a scenario and write its record."""

from __future__ import annotations

import signal
import time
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
        video_size: Optional[str] = typer.Option(None, "--video-size", metavar="WxH",
                                                 help="Video frame size in pixels, even (default 640x480; needs --video)."),
        camera: Optional[str] = typer.Option(None, "--camera", metavar="follow|side|front|top",
                                             help="Video camera view, following the characters (default follow; "
                                                  "needs --video)."),
        commands: Optional[Path] = typer.Option(None, "--commands", help="Timed command script (lines 'T CMD')."),
        command: Optional[List[str]] = typer.Option(None, "--command", help="A timed command, e.g. '2.0 sit'. Repeatable."),
        duration: Optional[float] = typer.Option(None, help="Override the scenario's duration (s)."),
        n: Optional[int] = typer.Option(None, "--n", help="Number of characters, for scenarios that take it (crowd)."),
        learned: Optional[Path] = typer.Option(None, "--learned", help="Learned pre-conditions: a bundle file "
                                               "(.zip), an imported bundle's name (`stuntman bundle import`), a "
                                               "model file (.skops) or a directory of model files "
                                               "(<controller>-<kind>.skops from `stuntman learn train`)."),
        param: Optional[List[str]] = typer.Option(None, "--param", help="NAME=VALUE for a parametrised scenario "
                                                  "(e.g. falls: direction=left). Repeatable."),
        pool: Optional[List[str]] = typer.Option(None, "--pool", help="Change the scenario's controller pool: "
                                                 "+NAME adds a controller, -NAME removes one (c0:+NAME for one "
                                                 "character). Repeatable."),
        arbitration: str = typer.Option("score", "--arbitration", help="How the supervisor picks among "
                                        "controllers that serve the same goal: score (the paper's integer "
                                        "scores) or success (the highest calibrated success probability from "
                                        "the --learned models)."),
        height: Optional[float] = body_options.HEIGHT,
        mass: Optional[float] = body_options.MASS,
        sex: Optional[str] = body_options.SEX,
        friction: Optional[float] = body_options.FRICTION,
    ) -> None:
        """Run a scenario and write its record (events.jsonl, summary.json, trajectory.npz, model.xml,
        timeline.png, and video.mp4 with --video)."""
        import stuntman
        from stuntman.control.commands import CommandError, load_script, parse
        from stuntman.scenarios.runner import RunDirError, check_duration, check_out

        started_s = time.perf_counter()
        try:
            video_opts = _video_options(video, video_size, camera)
            cmds = list(load_script(commands)) if commands is not None else []
            cmds += [parse(c, "--command") for c in (command or [])]
            if duration is not None:
                check_duration(duration)
            if out is not None:
                check_out(out)
            params = {"n": n} if n is not None else {}
            for p in param or []:
                if "=" not in p:
                    raise CommandError(f"--param {p!r} must look like NAME=VALUE")
                k, v = p.split("=", 1)
                params[k.strip()] = v.strip()
            params.update(body_options.overrides(height, mass, sex, friction))
            r = stuntman.run(scenario, seed=seed, out=out, commands=cmds, video=video_opts, duration=duration,
                             params=params or None, learned=learned, pool=pool or (), handle_signals=True,
                             arbitration=arbitration)
        except (KeyError, CommandError, RunDirError, ValueError) as e:
            msg = e.args[0] if isinstance(e, KeyError) and e.args else str(e)
            _fail(str(msg))
            return
        s = r.summary
        for m in s.get("learned_models", []):  # what --learned attached
            typer.echo(f"learned pre-condition: {m['controller']} for {m['character']} ({m['kind']}, "
                       f"{m['classifier']}) from {m['source']}")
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
        if "video" in s:
            v = s["video"]
            typer.echo(f"video.mp4: {v['frames']} frames, {v.get('size', '')}, camera {v.get('camera', '')}, "
                       f"rendered in {v.get('seconds', 0):.1f} s ({v['fps_render']} frames/s)")
        if r.out_dir is not None:
            typer.echo(f"done in {time.perf_counter() - started_s:.1f} s; outputs in {r.out_dir}: "
                       f"{', '.join(_written(r.out_dir))}")
        if r.status == "interrupted":
            typer.echo(f"error: run {s['reason']} at t={s['sim_time']:.3f} s; record kept in {r.out_dir}", err=True)
            raise typer.Exit(128 + int(getattr(signal, s.get("signal", "SIGINT"), signal.SIGINT)))
        if r.status != "ok":
            typer.echo(f"error: run went unstable at t={s['sim_time']:.3f} s: {s['reason']}; record kept in {r.out_dir}",
                       err=True)
            raise typer.Exit(EXIT_UNSTABLE)


def _video_options(video: bool, size: str | None, camera: str | None):
    """``False`` without ``--video`` (ValueError if a video option is given anyway), else the
    ``VideoOptions`` of ``--video-size`` / ``--camera`` with a progress bar; ValueError, one line, for
    a bad size or camera."""
    from stuntman.render.video import DEFAULT_CAMERA, VideoOptions, parse_video_size

    if not video:
        given = [name for name, value in (("--video-size", size), ("--camera", camera)) if value is not None]
        if given:
            raise ValueError(f"{' and '.join(given)} only appl{'ies' if len(given) == 1 else 'y'} to the video: "
                             "add --video")
        return False
    width, height = parse_video_size(size) if size is not None else (VideoOptions.width, VideoOptions.height)
    return VideoOptions(width=width, height=height, camera=camera or DEFAULT_CAMERA, progress=True)


def _written(out_dir: Path) -> list[str]:
    """Names of the entries of a run directory as written (folders with a trailing '/')."""
    return sorted(p.name + ("/" if p.is_dir() else "") for p in Path(out_dir).iterdir())
