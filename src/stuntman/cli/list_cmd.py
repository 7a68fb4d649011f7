"""``stuntman list``: characters, controllers and scenarios."""

from __future__ import annotations

import json
from pathlib import Path
from typing import List, Optional

import typer

from stuntman.cli.common import EXIT_UNSTABLE
from stuntman.cli.common import fail as _fail


def register(app: typer.Typer) -> None:
    @app.command("list")
    def list_(as_json: bool = typer.Option(False, "--json", help="Machine-readable output.")) -> None:
        """List characters, controllers and scenarios."""
        from stuntman.characters import KINDS
        from stuntman.controllers import registry as creg
        from stuntman.scenarios import registry as sreg

        ctrls = creg.registry()
        scens = sreg.registry()
        data = {
            "characters": list(KINDS),
            "controllers": [{"name": n, "package": pkg, "characters": list(c.characters),
                             "summary": (c.__doc__ or "").strip().splitlines()[0] if c.__doc__ else ""}
                            for n, entries in sorted(ctrls.items()) for c, pkg in entries],
            "scenarios": [{"name": n, "package": pkg, "description": f().description}
                          for n, (f, pkg) in sorted(scens.items())],
        }
        if as_json:
            typer.echo(json.dumps(data, indent=2))
            return
        typer.echo("characters:")
        for k in data["characters"]:
            typer.echo(f"  {k}")
        typer.echo("controllers:")
        for c in data["controllers"]:
            typer.echo(f"  {c['name']:<14} [{c['package']}] ({', '.join(c['characters'])}) {c['summary']}")
        typer.echo("scenarios:")
        for s in data["scenarios"]:
            typer.echo(f"  {s['name']:<14} [{s['package']}] {s['description']}")
