"""``stuntman list``: characters, controllers and scenarios (and plugins that could not be loaded)."""

from __future__ import annotations

import json

import typer


def register(app: typer.Typer) -> None:
    @app.command("list")
    def list_(as_json: bool = typer.Option(False, "--json", help="Machine-readable output: everything "
                                           "`stuntman describe` shows, for every controller and scenario.")) -> None:
        """List characters, controllers and scenarios, one sentence each; report plugins that were skipped."""
        from stuntman.characters import KINDS
        from stuntman.controllers import registry as creg
        from stuntman.describe import describe_controller, describe_scenario, summary
        from stuntman.scenarios import registry as sreg

        ctrls = creg.registry()
        problems = creg.plugin_problems() + sreg.plugin_problems()
        scenarios = []
        for n in sreg.names():
            try:
                scenarios.append(describe_scenario(n) if as_json else
                                 {"name": n, "package": sreg.registry()[n][1],
                                  "description": _scenario_sentence(sreg.get(n).description)})
            except KeyError as e:  # a plugin whose factory fails: reported, skipped
                problems.append(f"{e}; skipped")
        if as_json:
            controllers = []
            for n in sorted(ctrls):
                for impl in describe_controller(n)["implementations"]:
                    controllers.append({"name": n, **impl})
            data = {"characters": list(KINDS), "controllers": controllers, "scenarios": scenarios,
                    "plugin_problems": problems}
            typer.echo(json.dumps(data, indent=2))
            return
        typer.echo("characters:")
        for k in KINDS:
            typer.echo(f"  {k}")
        typer.echo("controllers:")
        for n, entries in sorted(ctrls.items()):
            for c, pkg in entries:
                typer.echo(f"  {n:<20} [{pkg}] ({', '.join(c.characters)}) {creg.source_file(c)}: {summary(c)}")
        typer.echo("scenarios:")
        for s in scenarios:
            typer.echo(f"  {s['name']:<20} [{s['package']}] {s['description']}")
        if problems:
            typer.echo("plugin problems (skipped):")
            for p in problems:
                typer.echo(f"  {p}")


def _scenario_sentence(text: str) -> str:
    from stuntman.describe import sentence

    return sentence(text)
