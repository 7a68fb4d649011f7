"""``stuntman explain``: why the supervisor chose what it chose."""

from __future__ import annotations

import json
from pathlib import Path
from typing import List, Optional

import typer

from stuntman.cli.common import EXIT_UNSTABLE
from stuntman.cli.common import fail as _fail


def register(app: typer.Typer) -> None:
    @app.command()
    def explain(
        run_dir: Path = typer.Argument(..., help="A run directory."),
        t: Optional[float] = typer.Option(None, "--t", help="Time (s): explain the arbitration nearest to it "
                                                            "(default: the last one)."),
        character: Optional[str] = typer.Option(None, help="Character (default: any)."),
    ) -> None:
        """Every controller's score and named conditions at an arbitration, and why the winner won."""
        from stuntman.explain import ExplainError, explain_text, nearest

        try:
            typer.echo(explain_text(nearest(run_dir, t, character)))
        except ExplainError as e:
            _fail(str(e))
