"""``stuntman describe``: what a scenario or a controller contains."""

from __future__ import annotations

import json

import typer

from stuntman.cli.common import fail as _fail


def register(app: typer.Typer) -> None:
    @app.command()
    def describe(
        name: str = typer.Argument(..., help="A scenario or controller name (see `stuntman list`)."),
        as_json: bool = typer.Option(False, "--json", help="Machine-readable output."),
    ) -> None:
        """A scenario's characters, pools, script, duration and parameters; or a controller's character kinds,
        pre-conditions, post-conditions and expected performance (with their AND/OR structure), nominal
        start and parameters."""
        from stuntman.controllers import registry as creg
        from stuntman.describe import controller_text, describe_controller, describe_scenario, scenario_text
        from stuntman.scenarios import registry as sreg

        scenarios, controllers = sreg.names(), creg.names()
        if name not in scenarios and name not in controllers:
            _fail(creg.unknown("scenario or controller", name, scenarios + controllers))
            return
        out = {}  # a name can be both (``kip``, ``tackle``): then both are described
        if name in scenarios:
            out["scenario"] = describe_scenario(name)
        if name in controllers:
            out["controller"] = describe_controller(name)
        if as_json:
            typer.echo(json.dumps(out, indent=2))
            return
        parts = [scenario_text(out["scenario"])] if "scenario" in out else []
        if "controller" in out:
            parts.append(controller_text(out["controller"]))
        typer.echo("\n\n".join(parts))
