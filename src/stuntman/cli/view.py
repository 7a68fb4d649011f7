"""CLI commands for looking at runs: ``stuntman view`` and ``stuntman graph`` (issue 7).

``stuntman view RUN_DIR [--open] [--out FILE] [--from S] [--to S]`` writes the self-contained replay page
(default ``RUN_DIR/replay.html``) and prints its path; ``--open`` opens it in the default browser.
``--from``/``--to`` embed only the poses of that time range (the time axis still spans the run); a long
run is decimated to at most ``render.replay.MAX_FRAMES`` poses. A run still going or killed (trajectory
parts but no trajectory.npz yet) can be viewed; a truncated last line of events.jsonl is dropped with a
warning.
``stuntman graph RUN_DIR... [--out STEM]`` draws the controller transition graph of one run or
aggregated over several to ``STEM.svg`` and ``STEM.png`` (default ``transition_graph`` in the first
RUN_DIR) and prints both paths.

Bad input (not a run directory, a missing record file) is one line ``error: ...`` on stderr naming
what is missing, exit code 2.
"""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from stuntman.cli.common import fail as _fail

DEFAULT_GRAPH_STEM = "transition_graph"


def register(app: typer.Typer) -> None:
    """Add ``view`` and ``graph`` to the main app."""

    @app.command()
    def view(
        run_dir: Path = typer.Argument(..., help="A run directory (from `stuntman run`)."),
        open_: bool = typer.Option(False, "--open", help="Open the page in the default web browser."),
        out: Optional[Path] = typer.Option(None, "--out", help="HTML file to write (default RUN_DIR/replay.html)."),
        t_from: Optional[float] = typer.Option(None, "--from", help="Start of the time range shown (s)."),
        t_to: Optional[float] = typer.Option(None, "--to", help="End of the time range shown (s)."),
    ) -> None:
        """Write a self-contained HTML page replaying the run in 3D (works offline, from the file alone)."""
        from stuntman.render.replay import RunDirError, write_replay

        try:
            path = write_replay(run_dir, out, t_from=t_from, t_to=t_to)
        except (RunDirError, ValueError, OSError) as e:
            _fail(str(e))
            return
        typer.echo(str(path))
        if open_:
            import webbrowser

            if not webbrowser.open(path.resolve().as_uri()):
                typer.echo(f"warning: no web browser could be opened; open {path} yourself", err=True)

    @app.command()
    def graph(
        run_dirs: List[Path] = typer.Argument(..., help="One or more run directories (aggregated)."),
        out: Optional[Path] = typer.Option(None, "--out", help="Output stem: writes STEM.svg and STEM.png "
                                                               "(default transition_graph in the first RUN_DIR)."),
    ) -> None:
        """Draw the controller transition graph (edges: cause and count) of one or many runs."""
        from stuntman.render.graph import draw_graph, transition_graph
        from stuntman.render.replay import RunDirError

        try:
            g = transition_graph(run_dirs)
            stem = out if out is not None else Path(run_dirs[0]) / DEFAULT_GRAPH_STEM
            svg, png = draw_graph(g, stem)
        except (RunDirError, ValueError, OSError) as e:
            _fail(str(e))
            return
        typer.echo(str(svg))
        typer.echo(str(png))
