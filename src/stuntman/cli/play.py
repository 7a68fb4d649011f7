"""``stuntman play``: run a scenario in real time and type commands while it runs.

Commands are the same strings as in scripts, without the time (``sit``, ``push 300 back 0.2``,
``c1: walk``); ``help`` lists them, ``quit`` ends the session (the record is written and the replay
command printed). A banner says what is running and how to type.

In a terminal (stdin and stdout both ttys) the console keeps two lines at the bottom: a live status line
(time, each character's active controller and its score, the COM state) and the prompt below it, which
keeps what is typed (tab completes command and controller names, up/down recall earlier lines, Ctrl-D on
an empty line lets the session run to its end, Ctrl-C stops it). Messages (the supervisor's answer to a
command: accepted, or refused with the reason; controller changes; errors) scroll above the status line.
Without a terminal (input from a pipe), lines are read as they come and status lines are printed as they
change. Where a display exists and ``--viewer`` is given, MuJoCo's viewer shows the simulation too.

Every command is logged (events.jsonl) with the exact time it acted, and written to ``session.txt`` in
the run directory: ``stuntman run SCENARIO --seed S --duration D --commands session.txt`` replays the
session exactly (with the same ``--pool`` edits).
"""

from __future__ import annotations

import os
import queue
import select
import shutil
import signal
import sys
import threading
import time
from pathlib import Path
from typing import List, Optional

import typer

from stuntman.cli import body_options

STATUS_PERIOD_S = 0.5  # status line refresh (wall time)
QUIT_WORDS = ("quit", "exit")
HELP_WORDS = ("help", "?")
PROMPT = "> "
HISTORY_MAX = 200


# --- consoles --------------------------------------------------------------------------------------------
class _PipeConsole:
    """Input from a pipe or file: a reader thread queues whole lines; output is plain lines."""

    def __init__(self):
        self._lines: "queue.Queue[str | None]" = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()
        self._last_status = ""

    def _read(self) -> None:
        for line in sys.stdin:
            self._lines.put(line.rstrip("\n"))
        self._lines.put(None)

    def poll(self) -> list:
        out = []
        while not self._lines.empty():
            out.append(self._lines.get())
        return out

    def message(self, text: str, err: bool = False) -> None:
        typer.echo(text, err=err)

    def status(self, text: str) -> None:
        if text != self._last_status:
            self._last_status = text
            typer.echo(text)

    def close(self) -> None:
        pass


class _TtyConsole:
    """A terminal: the status line and the prompt line stay at the bottom, messages scroll above them.
    Keys are read in cbreak mode (no echo; Ctrl-C still interrupts), so the console draws what is typed
    itself and a status refresh never lands in the typed text."""

    def __init__(self, words: list[str]):
        import termios
        import tty

        self.fd = sys.stdin.fileno()
        self.out = sys.stdout
        self._saved = termios.tcgetattr(self.fd)
        tty.setcbreak(self.fd)
        self.words = sorted(set(words))
        self.buf = ""
        self.history: list[str] = []
        self._hist_i = 0
        self._esc = ""
        self._status = ""
        self._drawn = False

    # drawing: the bottom two lines are [status] and [prompt + buffer]
    def _width(self) -> int:
        return max(20, shutil.get_terminal_size((100, 24)).columns)

    def _fit(self, text: str) -> str:
        w = self._width() - 1
        return text if len(text) <= w else text[:w - 3] + "..."

    def _prompt_line(self) -> str:
        room = self._width() - 1 - len(PROMPT)
        shown = self.buf if len(self.buf) <= room else "<" + self.buf[-(room - 1):]
        return PROMPT + shown

    def _draw(self, above: str | None = None) -> None:
        parts = []
        if self._drawn:
            parts.append("\r\x1b[2K\x1b[1A\r\x1b[2K")  # clear the prompt line, go up, clear the status line
        if above is not None:
            parts.append(above + "\n")
        parts.append(self._fit(self._status) + "\n\x1b[2K" + self._prompt_line())
        self.out.write("".join(parts))
        self.out.flush()
        self._drawn = True

    def message(self, text: str, err: bool = False) -> None:
        for line in text.splitlines() or [""]:
            self._draw(above=line)

    def status(self, text: str) -> None:
        self._status = text
        self._draw()

    # input
    def _complete(self) -> None:
        head, _, word = self.buf.rpartition(" ")
        matches = [w for w in self.words if w.startswith(word)]
        if len(matches) == 1:
            self.buf = (head + " " if head else "") + matches[0] + " "
        elif matches:
            common = os.path.commonprefix(matches)
            if len(common) > len(word):
                self.buf = (head + " " if head else "") + common
            else:
                self.message("  ".join(matches))

    def poll(self) -> list:
        lines: list = []
        got = False
        while select.select([self.fd], [], [], 0)[0]:
            data = os.read(self.fd, 1024)
            got = True
            if not data:
                lines.append(None)
                break
            for ch in data.decode("utf-8", "replace"):
                if self._esc:  # an escape sequence: up/down recall history, the rest is ignored
                    self._esc += ch
                    if len(self._esc) >= 3 or (len(self._esc) == 2 and ch != "["):
                        if self._esc in ("\x1b[A", "\x1b[B") and self.history:
                            step = -1 if self._esc == "\x1b[A" else 1
                            self._hist_i = min(len(self.history), max(0, self._hist_i + step))
                            self.buf = self.history[self._hist_i] if self._hist_i < len(self.history) else ""
                        self._esc = ""
                    continue
                if ch == "\x1b":
                    self._esc = ch
                elif ch in "\r\n":
                    line, self.buf = self.buf, ""
                    if line.strip():
                        self.history = (self.history + [line])[-HISTORY_MAX:]
                    self._hist_i = len(self.history)
                    self.message(PROMPT + line)  # what was typed stays in the scrollback
                    lines.append(line)
                elif ch in ("\x7f", "\x08"):
                    self.buf = self.buf[:-1]
                elif ch == "\x15":  # Ctrl-U
                    self.buf = ""
                elif ch == "\x03":  # Ctrl-C arriving as a key (the terminal is not the controlling one)
                    raise KeyboardInterrupt
                elif ch == "\x04":  # Ctrl-D
                    if not self.buf:
                        lines.append(None)
                elif ch == "\t":
                    self._complete()
                elif ch.isprintable():
                    self.buf += ch
        if got:
            self._draw()
        return lines

    def close(self) -> None:
        import termios

        termios.tcsetattr(self.fd, termios.TCSADRAIN, self._saved)
        if self._drawn:
            self.out.write("\r\x1b[2K\x1b[1A\r\x1b[2K" + self._fit(self._status) + "\n")
            self.out.flush()


# --- what the session says -------------------------------------------------------------------------------
def _status(session) -> str:
    parts = [f"t={session.t:6.2f}s"]
    for sup, s in zip(session.sups, session.sensors.sensors):
        a = sup.active.name if sup.active else "-"
        score = sup.score_history[-1][sup.controller_names.index(a.split("/")[0])] if sup.score_history and sup.active else 0
        parts.append(f"{sup.character}: {a} ({score}) com=({s.com[0]:+.2f},{s.com[2]:.2f}) |v|={s.com_speed:.2f}")
    return "  ".join(parts)


def _help(session) -> str:
    chars = [sup.character for sup in session.sups]
    lines = ["commands (typed without a time; they act at the next control tick):"]
    for sup in session.sups:
        lines.append(f"  {sup.character}: {', '.join(sup.command_words)}")
    lines.append("  push MAGNITUDE_N DIRECTION [DURATION_S]   e.g. push 300 back 0.2 (forward, back, left, right or deg)")
    if any(p.kind == "ball" for p in session.world.prop_configs):
        lines.append("  throw SPEED_MPS [DISTANCE_M [HEIGHT_OFFSET_M]]   a ball at the head, e.g. throw 5")
    if len(chars) > 1:
        lines.append(f"  prefix a character to address it, e.g. '{chars[1]}: {session.sups[1].command_words[0]}' "
                     f"(default {chars[0]})")
    lines.append("  help: this list;  quit: stop now and write the record;  Ctrl-D: let the session run to its end")
    return "\n".join(lines)


def _describe_event(e: dict) -> str | None:
    """A one-line message for a supervisor event worth telling the player about."""
    who, ev, what, reason = e.get("character"), e.get("event"), e.get("controller"), e.get("reason", "")
    if ev == "command" and reason.startswith("refused"):
        return f"{who}: {what or 'command'} {reason}"
    if ev == "command" and reason == "accepted":
        return f"{who}: {what} accepted"
    if ev == "command" and reason == "already active":
        return f"{who}: {what} is already active"
    if ev == "activate" and "/" not in (what or ""):
        return f"{who}: -> {what} ({reason})"
    if ev == "failure" and "/" not in (what or ""):
        return f"{who}: {what} failed: {reason}"
    return None


def _warm_up_rendering() -> None:
    import stuntman.render  # noqa: F401
    import stuntman.render.plots  # noqa: F401


class _Tee:
    """An event sink that also hands each event to ``watch``."""

    def __init__(self, sink, watch):
        self.sink, self.watch = sink, watch

    def __call__(self, e: dict) -> None:
        self.sink(e)
        self.watch(e)


def play(
    scenario: str = typer.Argument(..., help="Scenario name (see `stuntman list`; free play: play-2d, play-3d)."),
    seed: int = typer.Option(0),
    out: Optional[Path] = typer.Option(None, help="Run directory (default runs/<scenario>-seed<N>-<time>)."),
    duration: Optional[float] = typer.Option(None, help="Session length in simulated seconds (default: the scenario's)."),
    speed: float = typer.Option(1.0, help="Simulated seconds per wall second."),
    viewer: bool = typer.Option(False, "--viewer", help="Open MuJoCo's viewer (needs a display)."),
    pool: Optional[List[str]] = typer.Option(None, "--pool", help="Change the controller pool: +NAME adds a "
                                             "controller, -NAME removes one (c0:+NAME for one character). Repeatable."),
    height: Optional[float] = body_options.HEIGHT,
    mass: Optional[float] = body_options.MASS,
    sex: Optional[str] = body_options.SEX,
    friction: Optional[float] = body_options.FRICTION,
) -> None:
    """Run a scenario in real time, reading commands from a prompt while it runs."""
    from stuntman.control.commands import CommandError
    from stuntman.scenarios.runner import RunDirError, Session

    if not speed > 0 or speed == float("inf"):
        typer.echo("error: --speed must be a positive number", err=True)
        raise typer.Exit(2)
    try:
        params = body_options.overrides(height, mass, sex, friction)
        session = Session(scenario, seed=seed, out=out, duration=duration, pool=pool or (),
                          params=params or None)
    except (KeyError, CommandError, RunDirError, ValueError) as e:
        typer.echo(f"error: {e.args[0] if isinstance(e, KeyError) and e.args else e}", err=True)
        raise typer.Exit(2) from None
    words = sorted({w for sup in session.sups for w in sup.command_words}
                   | {"push", "throw", *QUIT_WORDS, *HELP_WORDS} | {f"{sup.character}:" for sup in session.sups})
    heard: list[dict] = []
    for sup in session.sups:
        sup.sink = _Tee(sup.sink, heard.append)
    view = None
    if viewer:
        if not os.environ.get("DISPLAY") and sys.platform.startswith("linux"):
            typer.echo("note: no display: showing the text status instead of the viewer", err=True)
        else:
            import mujoco.viewer

            view = mujoco.viewer.launch_passive(session.m, session.d)
    interactive = sys.stdin.isatty() and sys.stdout.isatty()
    pools = "; ".join(f"{sup.character} ({ch.info.kind}): {', '.join(sup.controller_names)}"
                      for sup, ch in zip(session.sups, session.world.characters))
    typer.echo(f"stuntman play {session.scenario.name} (seed {seed}): {session.duration:g} s simulated at {speed:g}x "
               f"real time.\npool: {pools}\ntype a command and Enter (e.g. 'push 300 back'); 'help' lists them, "
               "'quit' stops." + (" Tab completes." if interactive else ""))
    # the record's plots need matplotlib: import it while the session runs, so that quit is quick
    threading.Thread(target=_warm_up_rendering, daemon=True).start()
    console = _TtyConsole(words) if interactive else _PipeConsole()
    typed: list[str] = []
    wall0 = time.perf_counter()
    next_status = 0.0
    quit_at = None
    # Ctrl-C / SIGTERM: stop at the end of the current tick (never inside the physics), keep the record
    previous = {sig: signal.signal(sig, lambda signum, frame: session.interrupt(signum))
                for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        while True:
            for line in console.poll():
                if line is None:  # end of input: the session runs on to its end
                    continue
                text = line.strip()
                if not text:
                    continue
                if text in QUIT_WORDS:
                    quit_at = session.t
                    break
                if text in HELP_WORDS:
                    console.message(_help(session))
                    continue
                try:
                    c = session.submit(text)
                    typed.append(f"{c.t!r} {c.character}: {' '.join((c.verb,) + c.args)}")
                    if c.verb in ("push", "throw"):
                        console.message(f"{c.character}: {' '.join((c.verb,) + c.args)} at t={c.t:.2f} s")
                except (CommandError, ValueError, KeyError) as e:
                    console.message(f"error: {e.args[0] if isinstance(e, KeyError) and e.args else e}", err=True)
            if quit_at is not None or not session.tick():
                break
            while heard:
                msg = _describe_event(heard.pop(0))
                if msg:
                    console.message(msg)
            if view is not None:
                view.sync()
            now = time.perf_counter() - wall0
            ahead = session.t / speed - now
            if ahead > 0:
                time.sleep(ahead)
            if now >= next_status:
                next_status = now + STATUS_PERIOD_S
                console.status(_status(session))
    except KeyboardInterrupt:  # a Ctrl-C key read by the console itself
        session.interrupt(signal.SIGINT)
    finally:
        for sig in previous:  # a second Ctrl-C must not cut the record short
            signal.signal(sig, signal.SIG_IGN)
        console.close()
        if session.status == "interrupted":
            typer.echo(f"{session.reason} at t={session.t:.2f} s; writing the record...")
        elif quit_at is not None:
            typer.echo(f"quit at t={quit_at:.2f} s; writing the record...")
        t0 = time.perf_counter()
        try:
            result = session.finish()
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
        if view is not None:
            view.close()
    if result.out_dir is not None:
        edits = "".join(f" --pool {p}" for p in (pool or []))
        (result.out_dir / "session.txt").write_text(
            f"# stuntman play {scenario} --seed {seed}{edits}: commands as they acted\n" + "".join(t + "\n" for t in typed))
        typer.echo(f"session saved in {result.out_dir} ({time.perf_counter() - t0:.1f} s to write); replay it "
                   f"exactly with:\n  stuntman run {scenario} --seed {seed} --duration {result.summary['sim_time']:g}"
                   f"{edits} --commands {result.out_dir / 'session.txt'}")
    if result.status not in ("ok", "interrupted"):
        typer.echo(f"error: run went unstable: {result.summary['reason']}; record kept", err=True)
        raise typer.Exit(3)


def register(app: typer.Typer) -> None:
    app.command("play")(play)
