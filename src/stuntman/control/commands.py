"""Command strings (paper 5.1.4): from code, from a timed script file, or from ``--command "T CMD"``.

A timed command is ``T [CHARACTER:]VERB [ARGS...]``, e.g. ``2.0 sit``, ``3.5 c1: walk`` or
``4.0 push 300 back 0.2``. Script files hold one per line; ``#`` starts a comment. Verbs are the names of
the character's controllers plus the perturbation verbs (``push MAGNITUDE_N DIRECTION [DURATION_S]`` and ``throw SPEED_MPS [DISTANCE_M
[HEIGHT_OFFSET_M]]``, which needs a ball prop in the scene).

Limits (checked when a command is parsed, before anything is simulated or written; a violation is a
``CommandError``): a command's time is finite, >= 0 and <= ``MAX_COMMAND_TIME_S`` (the longest run,
``scenarios.runner.MAX_DURATION_S``); a line is at most ``MAX_LINE_CHARS`` characters; a script holds at
most ``MAX_COMMANDS`` commands and a script file is at most ``MAX_SCRIPT_BYTES`` bytes. The arguments of
``push`` and ``throw`` are checked against ``sim.perturb``'s limits by the runner (they depend on the
character and the scene).

Gait verbs (``GAIT_VERBS``, taken by the 3D ``walk`` while it is active): ``turn HEADING_DEG`` (walk toward
that world heading, degrees in [-``MAX_TURN_HEADING_DEG``, ``MAX_TURN_HEADING_DEG``], 0 the +x axis the
characters start facing, + to the left) and ``speed NAME`` (one of ``SPEED_NAMES``). Their arguments do not
depend on the scene, so ``parse`` checks them.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

PERTURBATION_VERBS = ("push", "throw")
MAX_COMMAND_TIME_S = 86400.0  # = scenarios.runner.MAX_DURATION_S: no command can act later than the longest run
MAX_COMMANDS = 100_000  # per run (script + --command + file); a 6 h run with a push every 5 s has 4,320
MAX_LINE_CHARS = 1000
MAX_SCRIPT_BYTES = 16 * 2**20
GAIT_VERBS = ("turn", "speed")
MAX_TURN_HEADING_DEG = 180.0
SPEED_NAMES = ("slow", "normal", "fast")


class CommandError(ValueError):
    """A malformed or unknown command; the message is one line and names the valid choices."""


@dataclasses.dataclass(frozen=True)
class TimedCommand:
    t: float
    verb: str
    args: tuple[str, ...] = ()
    character: str | None = None  # None: the scenario's first character
    source: str = ""

    def text(self) -> str:
        who = f"{self.character}: " if self.character else ""
        return f"{self.t:g} {who}{' '.join((self.verb,) + self.args)}"


def parse(line: str, source: str = "") -> TimedCommand:
    where = f" ({source})" if source else ""
    if len(line) > MAX_LINE_CHARS:
        raise CommandError(f"malformed command {line[:40].strip()!r}...{where}: longer than {MAX_LINE_CHARS} "
                           "characters")
    fmt = "expected 'T [CHARACTER:] VERB [ARGS]', e.g. '2.0 sit' or '4.0 push 300 back 0.2'"
    body = line.split("#", 1)[0].strip()
    parts = body.split()
    if len(parts) < 2:
        raise CommandError(f"malformed command {line.strip()!r}{where}: {fmt}")
    try:
        t = float(parts[0])
    except ValueError:
        raise CommandError(f"malformed command {line.strip()!r}{where}: the time {parts[0]!r} is not a number; "
                           f"{fmt}") from None
    if not math.isfinite(t) or t < 0:
        raise CommandError(f"malformed command {line.strip()!r}{where}: negative or non-finite time; {fmt}")
    if t > MAX_COMMAND_TIME_S:
        raise CommandError(f"malformed command {line.strip()!r}{where}: time {t:g} s is beyond the longest run "
                           f"({MAX_COMMAND_TIME_S:g} s)")
    rest = parts[1:]
    character = None
    if rest[0].endswith(":"):
        character, rest = rest[0][:-1], rest[1:]
    elif ":" in rest[0]:
        character, first = rest[0].split(":", 1)
        rest = [first] + rest[1:]
    if not rest or not rest[0]:
        raise CommandError(f"malformed command {line.strip()!r}{where}: no verb; {fmt}")
    if character is not None and not character:
        raise CommandError(f"malformed command {line.strip()!r}{where}: empty character name before ':'; {fmt}")
    verb, args = rest[0].lower(), tuple(rest[1:])
    if verb in GAIT_VERBS:
        try:
            check_gait_args(verb, args)
        except CommandError as e:
            raise CommandError(f"malformed command {line.strip()!r}{where}: {e}") from None
    return TimedCommand(t, verb, args, character, source)


def turn_heading_deg(args: tuple[str, ...]) -> float:
    """The heading (degrees) of ``turn HEADING_DEG``; CommandError (one line, naming the range) otherwise."""
    lim = MAX_TURN_HEADING_DEG
    usage = (f"'turn' takes one heading in degrees from {-lim:g} to {lim:g} (0: the initial facing, + left), "
             "e.g. 'turn 90'")
    if len(args) != 1:
        raise CommandError(f"{usage}; got {len(args)} arguments")
    try:
        h = float(args[0])
    except ValueError:
        raise CommandError(f"{usage}; {args[0]!r} is not a number") from None
    if not math.isfinite(h) or abs(h) > lim:
        raise CommandError(f"{usage}; {args[0]!r} is out of range")
    return h


def speed_name(args: tuple[str, ...]) -> str:
    """The speed name of ``speed NAME`` (lower case); CommandError (one line, naming the choices) otherwise."""
    usage = f"'speed' takes one of: {', '.join(SPEED_NAMES)}, e.g. 'speed fast'"
    if len(args) != 1:
        raise CommandError(f"{usage}; got {len(args)} arguments")
    name = args[0].lower()
    if name not in SPEED_NAMES:
        raise CommandError(f"{usage}; got {args[0]!r}")
    return name


def check_gait_args(verb: str, args: tuple[str, ...]) -> None:
    """CommandError (one line) unless ``args`` are valid for the gait verb ``verb`` (``GAIT_VERBS``)."""
    if verb == "turn":
        turn_heading_deg(args)
    elif verb == "speed":
        speed_name(args)


def parse_script(text: str, source: str = "<script>") -> list[TimedCommand]:
    """Every command of a script (one per line, ``#`` comments); CommandError on the first bad line or
    beyond ``MAX_COMMANDS`` commands."""
    out = []
    for i, line in enumerate(text.splitlines(), 1):
        if line.split("#", 1)[0].strip():
            if len(out) >= MAX_COMMANDS:
                raise CommandError(f"too many commands in {source}: more than {MAX_COMMANDS} (the maximum per run)")
            out.append(parse(line, f"{source}:{i}"))
    return out


def load_script(path: str | Path) -> list[TimedCommand]:
    p = Path(path)
    try:
        if not p.is_file():
            raise CommandError(f"command file {str(p)!r} does not exist or is not a regular file")
        size = p.stat().st_size
        if size > MAX_SCRIPT_BYTES:
            raise CommandError(f"command file {str(p)!r} is {size} bytes; the maximum is {MAX_SCRIPT_BYTES}")
        text = p.read_bytes()[:MAX_SCRIPT_BYTES + 1].decode("utf-8")
    except UnicodeDecodeError:
        raise CommandError(f"command file {str(p)!r} is not a text file (not UTF-8)") from None
    except OSError as e:
        raise CommandError(f"command file {str(p)!r} cannot be read: {e.strerror or e}") from None
    return parse_script(text, str(p))
