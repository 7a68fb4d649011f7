"""Command strings (paper 5.1.4): from code, from a timed script file, or from ``--command "T CMD"``.

A timed command is ``T [CHARACTER:]VERB [ARGS...]``, e.g. ``2.0 sit``, ``3.5 c1: walk`` or
``4.0 push 300 back 0.2``. Script files hold one per line; ``#`` starts a comment. Verbs are the names of
the character's controllers plus the perturbation verbs (``push MAGNITUDE_N DIRECTION [DURATION_S]`` and ``throw SPEED_MPS [DISTANCE_M
[HEIGHT_OFFSET_M]]``, which needs a ball prop in the scene).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

PERTURBATION_VERBS = ("push", "throw")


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
    rest = parts[1:]
    character = None
    if rest[0].endswith(":"):
        character, rest = rest[0][:-1], rest[1:]
    elif ":" in rest[0]:
        character, first = rest[0].split(":", 1)
        rest = [first] + rest[1:]
    if not rest or not rest[0]:
        raise CommandError(f"malformed command {line.strip()!r}{where}: no verb; {fmt}")
    return TimedCommand(t, rest[0].lower(), tuple(rest[1:]), character, source)


def parse_script(text: str, source: str = "<script>") -> list[TimedCommand]:
    out = []
    for i, line in enumerate(text.splitlines(), 1):
        if line.split("#", 1)[0].strip():
            out.append(parse(line, f"{source}:{i}"))
    return out


def load_script(path: str | Path) -> list[TimedCommand]:
    p = Path(path)
    if not p.is_file():
        raise CommandError(f"command file {str(p)!r} does not exist")
    try:
        text = p.read_text()
    except UnicodeDecodeError:
        raise CommandError(f"command file {str(p)!r} is not a text file") from None
    return parse_script(text, str(p))
