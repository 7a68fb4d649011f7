"""``stuntman bundle export|import``: send a controller to a colleague."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from stuntman.cli.common import fail as _fail

bundle_app = typer.Typer(no_args_is_help=True, help="Controller bundles: export and import.")


@bundle_app.command("export")
def export_cmd(
    controller: str = typer.Argument(...),
    file: Path = typer.Argument(..., help="Bundle file to write (e.g. balance.stuntman.zip)."),
    model: Optional[Path] = typer.Option(None, help="A learned pre-condition model (.skops) to include."),
    author: str = typer.Option("", help="Author, for the metadata."),
    version: str = typer.Option("1.0", help="The bundle's own version."),
    character: Optional[str] = typer.Option(None, help="Character kind, where the controller has several."),
) -> None:
    """Write a bundle: parameters, learned pre-condition, character and feature spec, metadata."""
    from stuntman.bundle import BundleError, export_bundle
    from stuntman.learn.modelfile import ModelFileError

    try:
        p = export_bundle(controller, file, model=model, author=author, version=version, character=character)
    except (BundleError, ModelFileError) as e:
        _fail(str(e))
        return
    typer.echo(f"bundle written to {p}")


@bundle_app.command("import")
def import_cmd(
    file: Path = typer.Argument(...),
    store: Optional[Path] = typer.Option(None, help="Bundle store (default $STUNTMAN_HOME/bundles)."),
) -> None:
    """Check a bundle (never executing code from it) and add it to the local bundle store."""
    from stuntman.bundle import BundleError, import_bundle

    try:
        dest, manifest, warnings = import_bundle(file, store)
    except BundleError as e:
        _fail(str(e))
        return
    for w in warnings:
        typer.echo(f"warning: {w}", err=True)
    m = manifest["metadata"]
    typer.echo(f"imported {manifest['controller']} ({', '.join(manifest['characters'])}; by {m.get('author') or 'unknown'}, "
               f"version {m.get('version')}) into {dest}")


def register(app: typer.Typer) -> None:
    app.add_typer(bundle_app, name="bundle")
