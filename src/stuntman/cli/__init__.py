"""The ``stuntman`` command line: a package with one module per command (or group of commands).

Thin: each module parses its arguments and calls the public API. Exit codes: 0 success; 2 bad input
(unknown scenario, controller, command, malformed file, existing output directory); 3 the run went
unstable (its record is kept). ``stuntman --version`` prints the version. Boolean options are shown in
``--help`` as flags (``--video``), not as options taking a value.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before anything imports mujoco

import sys  # noqa: E402

import typer  # noqa: E402
from typer.core import TyperGroup, TyperOption  # noqa: E402

from stuntman.cli.common import EXIT_BAD_INPUT, EXIT_UNSTABLE  # noqa: E402,F401


class _FlagOption(TyperOption):
    """A boolean flag: help shows it bare (``--video``), where typer's rich help would print ``<bool>``."""

    def display_type_rich(self, ctx):
        return None if self.is_flag else super().display_type_rich(ctx)


def _show_flags_as_flags(cmd) -> None:
    """Make every flag of ``cmd`` and of its subcommands (``--help`` included) a ``_FlagOption``."""
    params = list(cmd.params)
    help_option = cmd.get_help_option(typer.Context(cmd))
    if help_option is not None:
        params.append(help_option)
    for p in params:
        if type(p) is TyperOption and p.is_flag:
            p.__class__ = _FlagOption
    for sub in getattr(cmd, "commands", {}).values():
        _show_flags_as_flags(sub)


class _Group(TyperGroup):
    """The root command group: fixes how flags are shown before anything is parsed or printed."""

    def main(self, *args, **kwargs):
        _show_flags_as_flags(self)
        return super().main(*args, **kwargs)


app = typer.Typer(cls=_Group, add_completion=False, no_args_is_help=True,
                  help="stuntman: composable controllers for physics-based character animation.")


def _version(value: bool) -> None:
    if value:
        from stuntman import __version__

        typer.echo(f"stuntman {__version__}")
        raise typer.Exit(0)


@app.callback()
def _root(version: bool = typer.Option(False, "--version", is_eager=True, callback=_version,
                                       help="Print the version and exit.")) -> None:
    """stuntman: composable controllers for physics-based character animation."""


def _register() -> None:
    from stuntman.cli import bundle, describe, evaluate, explain, learn, list_cmd, play, run, tune, view

    for module in (list_cmd, describe, run, evaluate, explain, view, play, learn, tune, bundle):
        module.register(app)


_register()


def main() -> None:
    try:
        app()
    except KeyboardInterrupt:
        sys.exit(130)


if __name__ == "__main__":
    main()
