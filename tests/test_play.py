"""`stuntman play`: a scripted live session is logged and replays exactly from its log."""

from __future__ import annotations

import fcntl
import json
import os
import pty
import select
import struct
import subprocess
import sys
import termios
import time

import numpy as np

import stuntman


def test_scripted_play_session_replays_to_the_same_trajectory(tmp_path):
    out, replay = tmp_path / "play", tmp_path / "replay"
    typed = "push 120 back 0.2\nnot-a-command\nc0: push 500 forward 0.2\n"
    p = subprocess.run([sys.executable, "-m", "stuntman.cli", "play", "stand-2d", "--speed", "20", "--duration", "3",
                        "--out", str(out)], input=typed, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert "unknown command 'not-a-command'" in p.stderr  # a bad command is reported, the session goes on
    session = (out / "session.txt").read_text().splitlines()
    assert len([ln for ln in session if not ln.startswith("#")]) == 2
    events = [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines()]
    assert sum(e["event"] == "push" for e in events) == 3  # two typed + the scenario's own at ~2 s
    r = subprocess.run([sys.executable, "-m", "stuntman.cli", "run", "stand-2d", "--seed", "0", "--duration", "3",
                        "--commands", str(out / "session.txt"), "--out", str(replay)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    a, b = np.load(out / "trajectory.npz"), np.load(replay / "trajectory.npz")
    assert a["qpos"].shape == b["qpos"].shape and np.array_equal(a["qpos"], b["qpos"])
    assert np.array_equal(a["qvel"], b["qvel"])


def test_free_play_scenarios_have_the_full_pool_and_no_script():
    from stuntman.controllers import registry as creg
    from stuntman.scenarios import registry as sr

    for name, kind in (("play-2d", "terminator2d"), ("play-3d", "skeleton3d")):
        sc = sr.get(name)
        assert sc.script == [] and [c.kind for c in sc.characters] == [kind]
        r = stuntman.run(name, seed=0, write=False, duration=3.0)
        assert r.sequence() == ["balance"] and r.summary["characters"]["c0"]["final"]["standing"]
        # every controller of its kind that joins pools by default (learned policies join only when named)
        assert set(creg.pool_names(kind)) <= set(r.events[0]["scores"]) <= set(creg.names(kind))
        assert not any(e["event"] == "push" for e in r.events)


# --- a live session in a pseudo-terminal, its screen read by a terminal emulator (pyte) ----------------------
COLS, ROWS = 140, 30


class _Terminal:
    def __init__(self, args, cwd):
        import pyte

        self.master, slave = pty.openpty()
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", ROWS, COLS, 0, 0))
        env = dict(os.environ, TERM="xterm", COLUMNS=str(COLS), LINES=str(ROWS))
        def controlling_terminal():  # as in a real terminal: Ctrl-C sends SIGINT to the session
            os.setsid()
            fcntl.ioctl(0, termios.TIOCSCTTY, 0)

        self.p = subprocess.Popen([sys.executable, "-m", "stuntman.cli", *args], stdin=slave, stdout=slave,
                                  stderr=slave, cwd=cwd, env=env, close_fds=True, preexec_fn=controlling_terminal)
        os.close(slave)
        self.screen = pyte.Screen(COLS, ROWS)
        self.stream = pyte.ByteStream(self.screen)
        self.seen: list[str] = []  # every line that was ever on the screen

    def pump(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            r, _, _ = select.select([self.master], [], [], 0.05)
            if r:
                try:
                    data = os.read(self.master, 65536)
                except OSError:  # the child closed the terminal
                    return
                if not data:
                    return
                self.stream.feed(data)
                self.seen += [ln.rstrip() for ln in self.screen.display if ln.strip()]

    def wait_for(self, text: str, timeout: float = 60.0) -> float:
        t0 = time.monotonic()
        while not any(text in ln for ln in self.seen):
            if time.monotonic() - t0 > timeout or self.p.poll() is not None and not self._more():
                raise AssertionError(f"{text!r} never appeared; screen:\n" + "\n".join(self.screen.display))
            self.pump(0.1)
        return time.monotonic() - t0

    def _more(self) -> bool:
        return bool(select.select([self.master], [], [], 0.2)[0])

    def type(self, text: str) -> None:
        os.write(self.master, text.encode())

    def cursor_line(self) -> str:
        return self.screen.display[self.screen.cursor.y].rstrip()


def test_play_in_a_terminal_keeps_the_prompt_apart_from_the_status_line(tmp_path):
    out = tmp_path / "live"
    term = _Terminal(["play", "play-2d", "--duration", "60", "--speed", "1", "--out", str(out)], cwd=tmp_path)
    try:
        term.wait_for("stuntman play play-2d (seed 0)")  # the banner
        term.wait_for("'help' lists them")
        term.wait_for("t=")  # the status line
        term.type("help\r")
        term.wait_for("commands (typed without a time")
        term.wait_for("push MAGNITUDE_N DIRECTION")
        term.type("push 40 ba")  # typed, not yet entered, while the status line refreshes
        term.pump(0.3)
        before = term.screen.display[term.screen.cursor.y - 1]
        term.pump(1.5)  # at least two refreshes (every 0.5 s)
        status = term.screen.display[term.screen.cursor.y - 1].rstrip()
        assert term.cursor_line() == "> push 40 ba"  # the typed text is intact, on its own line
        assert status.startswith("t=") and "push" not in status and status != before.rstrip()
        term.type("ck\r")
        term.wait_for("c0: push 40 back at t=")
        term.type("sit\r")  # free play has no chair: the supervisor refuses, and says why
        term.wait_for("c0: sit refused: pre-conditions failed")
        term.type("quit\r")
        quit_s = term.wait_for("quit at t=", timeout=10)
        assert quit_s < 3.0  # the message comes at once
        term.wait_for("session saved in", timeout=120)
        assert term.p.wait(timeout=60) == 0
    finally:
        if term.p.poll() is None:
            term.p.kill()
        os.close(term.master)
    session = [ln for ln in (out / "session.txt").read_text().splitlines() if not ln.startswith("#")]
    assert len(session) == 2 and "c0: push 40 back" in session[0] and "c0: sit" in session[1]
    events = [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines()]
    assert any(e["event"] == "command" and e["reason"].startswith("refused") for e in events)


def test_ctrl_c_in_a_terminal_stops_the_session_and_keeps_the_record(tmp_path):
    out = tmp_path / "live"
    term = _Terminal(["play", "play-2d", "--duration", "60", "--out", str(out)], cwd=tmp_path)
    try:
        term.wait_for("t=")
        term.type("\x03")
        term.wait_for("interrupted by SIGINT at t=", timeout=10)
        term.wait_for("session saved in", timeout=120)
        assert term.p.wait(timeout=60) == 0
    finally:
        if term.p.poll() is None:
            term.p.kill()
        os.close(term.master)
    assert json.loads((out / "summary.json").read_text())["status"] == "interrupted"
    assert (out / "session.txt").is_file()
