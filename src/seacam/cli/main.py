"""The ``seacam`` command: mounts one group per part, turns SeacamError into exit code 2."""

from __future__ import annotations

import sys

import click
import typer

from seacam import __version__
from seacam.errors import SeacamError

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


from seacam.cli import attitude, camera, demo, search, sim  # noqa: E402  (the groups)

app.add_typer(camera.app, name="camera")
app.add_typer(sim.app, name="sim")
app.add_typer(attitude.app, name="attitude")
app.add_typer(search.app, name="search")
app.command("demo")(demo.demo)


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return its exit code (2 for bad input, one line on stderr)."""
    command = typer.main.get_command(app)
    try:
        code = command.main(args=argv, prog_name="seacam", standalone_mode=False)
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
    return code if isinstance(code, int) else 0  # typer returns 130 for Ctrl-C, a command's typer.Exit code


if __name__ == "__main__":
    sys.exit(main())
