"""``stuntman explain``: why the supervisor chose what it chose."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from stuntman.cli.common import fail as _fail


def register(app: typer.Typer) -> None:
    @app.command()
    def explain(
        run_dir: Path = typer.Argument(..., help="A run directory."),
        t: Optional[float] = typer.Option(None, "--t", help="Time (s) within the run: explain the arbitration "
                                                            "nearest to it (default: the last one)."),
        character: Optional[str] = typer.Option(None, help="Character (default: any)."),
    ) -> None:
        """Every controller's score and named conditions (with their AND/OR structure) at an arbitration, and
        why the winner won; after a failure, the check that failed."""
        from stuntman.explain import explain as explain_run

        if run_dir.exists() and not run_dir.is_dir():
            _fail(f"{str(run_dir)!r} is a file, not a run directory")
        try:
            typer.echo(explain_run(run_dir, t, character))
        except ValueError as e:  # ExplainError, or a damaged record (sim.record's errors are ValueErrors)
            _fail(str(e))
