"""``stuntman play``: run a scenario in real time and type commands while it runs.

Commands are the same strings as in scripts, without the time (``sit``, ``push 300 back 0.2``,
``c1: walk``); ``quit`` ends the session. With a terminal, input has history and tab completion of command and
controller names (readline); the end of input lets the session run to its end, Ctrl-C stops it. Where a display exists and ``--viewer`` is given, MuJoCo's viewer shows the
simulation; otherwise a live text status line shows time, each character's active controller and its score,
and the COM state. Every command is logged (events.jsonl) with the exact time it acted, and written to
``session.txt`` in the run directory: ``stuntman run SCENARIO --seed S --duration D --commands session.txt``
replays the session exactly.
"""

from __future__ import annotations

import os
import queue
import sys
import threading
import time
from pathlib import Path
from typing import Optional

import typer

from stuntman.cli import body_options

STATUS_PERIOD_S = 0.5


def _reader(lines: "queue.Queue[str | None]", words: list[str]) -> None:
    interactive = sys.stdin.isatty()
    if interactive:
        try:
            import readline

            readline.set_completer(lambda text, i: ([w for w in words if w.startswith(text)] + [None])[i])
            readline.parse_and_bind("tab: complete")
        except ImportError:  # pragma: no cover - readline is missing on some platforms
            pass
    while True:
        try:
            line = input("> " if interactive else "")
        except EOFError:
            lines.put(None)
            return
        lines.put(line)


def _status(session) -> str:
    parts = [f"t={session.t:6.2f}s"]
    for sup, s in zip(session.sups, session.sensors.sensors):
        a = sup.active.name if sup.active else "-"
        score = sup.score_history[-1][sup.controller_names.index(a.split("/")[0])] if sup.score_history and sup.active else 0
        parts.append(f"{sup.character}: {a} ({score}) com=({s.com[0]:+.2f},{s.com[2]:.2f}) |v|={s.com_speed:.2f}")
    return "  ".join(parts)


def play(
    scenario: str = typer.Argument(..., help="Scenario name (see `stuntman list`)."),
    seed: int = typer.Option(0),
    out: Optional[Path] = typer.Option(None, help="Run directory (default runs/<scenario>-seed<N>-<time>)."),
    duration: Optional[float] = typer.Option(None, help="Session length in simulated seconds (default: the scenario's)."),
    speed: float = typer.Option(1.0, help="Simulated seconds per wall second."),
    viewer: bool = typer.Option(False, "--viewer", help="Open MuJoCo's viewer (needs a display)."),
    height: Optional[float] = body_options.HEIGHT,
    mass: Optional[float] = body_options.MASS,
    sex: Optional[str] = body_options.SEX,
    friction: Optional[float] = body_options.FRICTION,
) -> None:
    """Run a scenario in real time, reading commands from a prompt while it runs."""
    from stuntman.control.commands import CommandError
    from stuntman.scenarios.runner import RunDirError, Session

    if speed <= 0:
        typer.echo("error: --speed must be positive", err=True)
        raise typer.Exit(2)
    try:
        params = body_options.overrides(height, mass, sex, friction)
        session = Session(scenario, seed=seed, out=out, duration=duration, params=params or None)
    except (KeyError, CommandError, RunDirError, ValueError) as e:
        typer.echo(f"error: {e.args[0] if isinstance(e, KeyError) and e.args else e}", err=True)
        raise typer.Exit(2) from None
    words = sorted({w for sup in session.sups for w in sup.command_words} | {"push", "throw", "quit"})
    view = None
    if viewer:
        if not os.environ.get("DISPLAY") and sys.platform.startswith("linux"):
            typer.echo("note: no display: showing the text status instead of the viewer", err=True)
        else:
            import mujoco.viewer

            view = mujoco.viewer.launch_passive(session.m, session.d)
    lines: "queue.Queue[str | None]" = queue.Queue()
    threading.Thread(target=_reader, args=(lines, words), daemon=True).start()
    typed: list[str] = []
    wall0 = time.perf_counter()
    next_status = 0.0
    tty = sys.stdout.isatty()
    try:
        while True:
            while not lines.empty():
                line = lines.get()
                if line is None:  # end of input: the session runs on to its end
                    continue
                if line.strip() in ("quit", "exit"):
                    session.done = True
                    break
                if not line.strip():
                    continue
                try:
                    c = session.submit(line.strip())
                    typed.append(f"{c.t!r} {c.character}: {' '.join((c.verb,) + c.args)}")
                except (CommandError, ValueError) as e:
                    typer.echo(f"error: {e}", err=True)
            if not session.tick():
                break
            if view is not None:
                view.sync()
            now = time.perf_counter() - wall0
            ahead = session.t / speed - now
            if ahead > 0:
                time.sleep(ahead)
            if now >= next_status:
                next_status = now + STATUS_PERIOD_S
                typer.echo(("\r" if tty else "") + _status(session), nl=not tty)
    except KeyboardInterrupt:
        pass
    finally:
        if tty:
            typer.echo("")
        result = session.finish()
        if view is not None:
            view.close()
    if result.out_dir is not None:
        (result.out_dir / "session.txt").write_text(
            f"# stuntman play {scenario} --seed {seed}: commands as they acted\n" + "".join(t + "\n" for t in typed))
        typer.echo(f"session saved in {result.out_dir}; replay it exactly with:\n  stuntman run {scenario} --seed {seed} "
                   f"--duration {session.duration:g} --commands {result.out_dir / 'session.txt'}")
    if result.status != "ok":
        typer.echo(f"error: run went unstable: {result.summary['reason']}; record kept", err=True)
        raise typer.Exit(3)


def register(app: typer.Typer) -> None:
    app.command("play")(play)
