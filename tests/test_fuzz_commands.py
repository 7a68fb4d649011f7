"""Property-based fuzzing of command strings and command files (issue 12): whatever the text, parsing and
validation raise nothing but CommandError (one line), and commands that pass run without a crash."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from stuntman.control.commands import CommandError, TimedCommand, load_script, parse, parse_script
from stuntman.scenarios.runner import Session, _validate

FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])

NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.floats(min_value=-1e6, max_value=1e6).map(lambda v: f"{v:g}"),
    st.integers(-10**30, 10**30).map(str),
    st.sampled_from(["nan", "NaN", "inf", "-inf", "Infinity", "1e309", "-0", "1e-320", "0x10", "1_0", "\u0661",
                     "+5", ".", "-", "1e", "0.2", "5", "10000", "10001", "60", "61", "40", "0.5", "20", "2"]))
WORDS = st.sampled_from(["push", "throw", "PUSH", "sit", "balance", "walk", "default", "fall", "stop", "dive",
                         "back", "left", "right", "forward", "front", "c0:", "c1:", "c0", "c9:", ":", "#", "::",
                         ":push", "c0:push", "\t", "\x00", "é"])
TOKEN = st.one_of(NUMBERS, WORDS, st.text(max_size=6))
LINE = st.lists(TOKEN, max_size=7).map(" ".join)
TIMED_LINE = st.tuples(NUMBERS, st.lists(st.one_of(WORDS, NUMBERS), min_size=1, max_size=5)).map(
    lambda p: " ".join([p[0], *p[1]]))


@pytest.fixture(scope="module")
def sessions():
    """A 3D session (push only) and a 2D one with a ball (throw), built once: validation needs a world."""
    return [Session("stand-3d", duration=0.1, write=False), Session("terminator-ball", duration=0.1, write=False)]


def _check(line: str, sessions) -> None:
    try:
        c = parse(line, "fuzz")
    except CommandError as e:
        assert str(e) and "\n" not in str(e)
        return
    assert isinstance(c, TimedCommand) and math.isfinite(c.t) and c.t >= 0
    for s in sessions:
        try:
            _validate([c], s.world, s.pools)
        except CommandError as e:
            assert str(e) and "\n" not in str(e)


@FUZZ
@given(line=st.one_of(LINE, TIMED_LINE, st.text(max_size=60)))
def test_command_strings_only_raise_command_error(sessions, line):
    _check(line, sessions)


@FUZZ
@given(text=st.one_of(st.lists(st.one_of(LINE, TIMED_LINE), max_size=12).map("\n".join), st.text(max_size=300)))
def test_command_scripts_only_raise_command_error(sessions, text):
    try:
        cmds = parse_script(text, "fuzz.txt")
    except CommandError as e:
        assert "\n" not in str(e)
        return
    for s in sessions:
        try:
            _validate(cmds, s.world, s.pools)
        except CommandError as e:
            assert "\n" not in str(e)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.one_of(st.binary(max_size=200), st.text(max_size=200).map(lambda t: t.encode("utf-8", "replace"))))
def test_command_files_only_raise_command_error(tmp_path, data):
    f = tmp_path / "script.txt"
    f.write_bytes(data)
    try:
        load_script(f)
    except CommandError as e:
        assert "\n" not in str(e)


@FUZZ
@given(text=st.one_of(LINE, st.text(max_size=40)))
def test_typed_console_commands_only_raise_command_error(sessions, text):
    """What `stuntman play` feeds to Session.submit."""
    try:
        sessions[0].submit(text)
    except CommandError as e:
        assert "\n" not in str(e)


PUSH = st.tuples(st.floats(0.0, 0.3), st.floats(1.0, 10000.0), st.sampled_from(["forward", "back", "0", "180"]),
                 st.floats(0.01, 60.0))


@settings(max_examples=8, deadline=None)
@given(pushes=st.lists(PUSH, min_size=1, max_size=3))
def test_valid_pushes_run_without_a_crash(pushes):
    """Anything validation accepts is simulated without an exception: ok, or stopped as unstable."""
    cmds = [f"{t:.3f} push {mag:.1f} {d} {dur:.3f}" for t, mag, d, dur in pushes]
    try:
        s = Session("stand-2d", commands=cmds, duration=0.4, write=False)
    except CommandError as e:
        assert "overlapping" in str(e)
        return
    while s.tick():
        pass
    r = s.finish()
    assert r.status in ("ok", "unstable")
    assert np.isfinite(r.trajectory["qpos"]).all()
