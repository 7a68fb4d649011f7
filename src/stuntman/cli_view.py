"""CLI commands for looking at runs: ``stuntman view`` and ``stuntman graph`` (issue 7)."""

from __future__ import annotations

import typer


def register(app: typer.Typer) -> None:
    """Add this module's commands to the main app (none yet)."""
