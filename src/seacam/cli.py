"""The ``seacam`` command: mounts one group per part, turns SeacamError into exit code 2."""

from __future__ import annotations

import importlib
import importlib.util
import sys

import click
import typer

from seacam import __version__
from seacam.errors import SeacamError

# group name -> module holding its typer app (`app`). A part appears once its cli exists.
GROUPS = {
    "camera": "seacam.geometry.cli",
    "sim": "seacam.sim.cli",
    "attitude": "seacam.attitude.cli",
    "search": "seacam.search.cli",
}

app = typer.Typer(
    name="seacam",
    help="Measure the world with the camera of a small unmanned aircraft at sea.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"seacam {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    """seacam <part> <verb> [options]."""


def module_exists(module_name: str) -> bool:
    """True if ``module_name`` can be found (its parent package may be missing too)."""
    try:
        return importlib.util.find_spec(module_name) is not None
    except ModuleNotFoundError:
        return False


def _mount_groups() -> None:
    for name, module_name in GROUPS.items():
        if not module_exists(module_name):
            continue
        module = importlib.import_module(module_name)
        app.add_typer(module.app, name=name)


_mount_groups()

from seacam import demo as _demo  # noqa: E402  (demo needs the groups' modules)

app.command("demo")(_demo.demo)


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return its exit code (2 for bad input, one line on stderr)."""
    command = typer.main.get_command(app)
    try:
        command.main(args=argv, prog_name="seacam", standalone_mode=False)
    except SeacamError as error:
        click.echo(f"seacam: error: {error}", err=True)
        return 2
    except click.exceptions.Abort:
        click.echo("seacam: aborted", err=True)
        return 1
    except click.exceptions.ClickException as error:
        click.echo(f"seacam: error: {error.format_message()}", err=True)
        return error.exit_code
    except typer.Exit as done:
        return done.exit_code
    except click.exceptions.Exit as done:
        return done.exit_code
    return 0


if __name__ == "__main__":
    sys.exit(main())
