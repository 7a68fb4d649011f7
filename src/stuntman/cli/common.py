"""Shared pieces of the command-line modules."""

from __future__ import annotations

import typer

EXIT_BAD_INPUT = 2
EXIT_UNSTABLE = 3


def fail(msg: str, code: int = EXIT_BAD_INPUT) -> None:
    """One line on stderr, then exit (2 for bad input)."""
    typer.echo(f"error: {msg}", err=True)
    raise typer.Exit(code)
