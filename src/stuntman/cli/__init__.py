"""The ``stuntman`` command line: a package with one module per command (or group of commands).

Thin: each module parses its arguments and calls the public API. Exit codes: 0 success; 2 bad input
(unknown scenario, controller, command, malformed file, existing output directory); 3 the run went
unstable (its record is kept).
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before anything imports mujoco

import sys  # noqa: E402

import typer  # noqa: E402

from stuntman.cli.common import EXIT_BAD_INPUT, EXIT_UNSTABLE  # noqa: E402,F401

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="stuntman: composable controllers for physics-based character animation.")


def _register() -> None:
    from stuntman.cli import bundle, evaluate, explain, learn, list_cmd, play, run, tune, view

    for module in (list_cmd, run, evaluate, explain, view, play, learn, tune, bundle):
        module.register(app)


_register()


def main() -> None:
    try:
        app()
    except KeyboardInterrupt:
        sys.exit(130)


if __name__ == "__main__":
    main()
