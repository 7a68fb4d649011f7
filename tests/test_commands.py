"""Tests for stuntman.control.commands: timed command strings and script files."""

from __future__ import annotations

import re

import pytest

from stuntman.control.commands import CommandError, TimedCommand, load_script, parse, parse_script

FORMAT_HINT = "T [CHARACTER:] VERB"


@pytest.mark.parametrize("line, t, character, verb, args", [
    ("2.0 sit", 2.0, None, "sit", ()),
    ("0 balance", 0.0, None, "balance", ()),
    ("3.5 c1: walk", 3.5, "c1", "walk", ()),
    ("3.5 c1:walk", 3.5, "c1", "walk", ()),
    ("3.5 c1:walk fast", 3.5, "c1", "walk", ("fast",)),
    ("4 push 300 back 0.2", 4.0, None, "push", ("300", "back", "0.2")),
    ("4.0 c2: push 300 left", 4.0, "c2", "push", ("300", "left")),
    ("  1e-1   SIT   ", 0.1, None, "sit", ()),  # whitespace, exponent, verbs are case-insensitive
    ("2.0 sit  # sit down", 2.0, None, "sit", ()),
    ("2.5\tdive\tforward", 2.5, None, "dive", ("forward",)),
])
def test_parse(line, t, character, verb, args):
    c = parse(line)
    assert isinstance(c, TimedCommand)
    assert (c.t, c.character, c.verb, c.args) == (t, character, verb, args)


def test_parse_keeps_source_and_round_trips_text():
    c = parse("3.5 c1: push 300 back 0.2", source="cli")
    assert c.source == "cli"
    assert c.text() == "3.5 c1: push 300 back 0.2"
    assert parse(c.text()) == TimedCommand(3.5, "push", ("300", "back", "0.2"), "c1", "")
    assert parse("2 sit").text() == "2 sit"


MALFORMED = ["sit", "x sit", "-1 sit", "", "   ", "# only a comment", "2.0 c1:", "2.0 c1: "]


@pytest.mark.parametrize("line", MALFORMED)
def test_malformed_lines_raise_one_line_command_error(line):
    with pytest.raises(CommandError) as exc:
        parse(line)
    msg = str(exc.value)
    assert msg and "\n" not in msg
    assert "malformed command" in msg
    assert repr(line.strip()) in msg  # names the offending text
    assert isinstance(exc.value, ValueError)


@pytest.mark.parametrize("line", [
    "sit", "", "   ",
    "x sit",
    "-1 sit",
])
def test_malformed_line_message_states_expected_format(line):
    with pytest.raises(CommandError, match=re.escape(FORMAT_HINT)):
        parse(line)


def test_malformed_message_names_the_problem():
    with pytest.raises(CommandError, match="not a number"):
        parse("x sit")
    with pytest.raises(CommandError, match="negative"):
        parse("-1 sit")
    with pytest.raises(CommandError, match="no verb"):
        parse("2.0 c1:")
    with pytest.raises(CommandError, match=r"\(my.txt:3\)"):
        parse("oops", source="my.txt:3")


@pytest.mark.parametrize("line", ["nan sit", "inf sit"])
def test_non_finite_time_is_rejected(line):
    with pytest.raises(CommandError):
        parse(line)


def test_parse_script_skips_comments_and_blank_lines():
    text = "\n".join([
        "# a scripted stunt",
        "",
        "   ",
        "1.0 balance",
        "   # indented comment",
        "2.0 c1: sit   # trailing comment",
        "4 push 300 back 0.2",
        "",
    ])
    cmds = parse_script(text, source="stunt.txt")
    assert [(c.t, c.character, c.verb, c.args) for c in cmds] == [
        (1.0, None, "balance", ()),
        (2.0, "c1", "sit", ()),
        (4.0, None, "push", ("300", "back", "0.2")),
    ]
    assert [c.source for c in cmds] == ["stunt.txt:4", "stunt.txt:6", "stunt.txt:7"]
    assert parse_script("") == [] and parse_script("# nothing\n\n") == []


def test_parse_script_error_names_the_line():
    with pytest.raises(CommandError) as exc:
        parse_script("1.0 balance\n# ok\nsit\n", source="stunt.txt")
    assert "stunt.txt:3" in str(exc.value) and "\n" not in str(exc.value)


def test_load_script(tmp_path):
    p = tmp_path / "stunt.txt"
    p.write_text("# header\n1.5 dive\n\n2.0 c1: sit\n")
    cmds = load_script(p)
    assert [(c.t, c.verb, c.character) for c in cmds] == [(1.5, "dive", None), (2.0, "sit", "c1")]
    assert cmds[0].source == f"{p}:2"
    assert load_script(str(p)) == cmds


def test_load_script_missing_file_or_directory(tmp_path):
    missing = tmp_path / "nope.txt"
    with pytest.raises(CommandError) as exc:
        load_script(missing)
    assert "nope.txt" in str(exc.value) and "\n" not in str(exc.value)
    with pytest.raises(CommandError):
        load_script(tmp_path)  # a directory is not a command file


def test_load_script_binary_file(tmp_path):
    p = tmp_path / "blob.bin"
    p.write_bytes(b"\xff\xfe\x00\x81")
    with pytest.raises(CommandError, match="not a text file"):
        load_script(p)
