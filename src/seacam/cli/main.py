"""The ``seacam`` command: mounts one group per part; every way a run can fail on the
user's side ends in exit code 2 and one line on stderr (docs/cli.md, "Errors")."""

from __future__ import annotations

import errno
import sys
import warnings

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


from seacam.cli import attitude, camera, demo, search, sim, thermal  # noqa: E402  (the groups)
from seacam.cli.options import respell  # noqa: E402

app.add_typer(camera.app, name="camera")
app.add_typer(sim.app, name="sim")
app.add_typer(attitude.app, name="attitude")
app.add_typer(search.app, name="search")
app.add_typer(thermal.app, name="thermal")
app.command("demo")(demo.demo)


def _click_family(name: str) -> tuple[type, ...]:
    """The exception classes ``name`` of click and of the click that typer >= 0.29 vendors
    (``typer._click``, which raises its own classes): a usage error may come from either."""
    modules = [click.exceptions]
    try:
        from typer._click import exceptions as vendored

        modules.append(vendored)
    except ImportError:  # typer < 0.29 raises click's own
        pass
    return tuple(dict.fromkeys(getattr(m, name) for m in modules if hasattr(m, name)))


_CLICK_ERRORS = _click_family("ClickException")
_EXITS = tuple(dict.fromkeys((typer.Exit, click.exceptions.Exit, *_click_family("Exit"))))
_ABORTS = tuple(dict.fromkeys((typer.Abort, click.exceptions.Abort, *_click_family("Abort"))))


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _usage_message(error) -> str:
    """What a click/typer usage error says, with the command it is about."""
    ctx = getattr(error, "ctx", None)
    if ctx is None:
        return _one_line(error.format_message())
    path = ctx.command_path
    where = path.partition(" ")[2] or path
    verbs = sorted(getattr(ctx.command, "commands", {}) or {})
    if verbs and "Missing command" in error.format_message():
        return f"{where}: missing command (one of: {', '.join(verbs)}); see '{path} --help'"
    return f"{where}: {_one_line(error.format_message())} (see '{path} --help')"


def command_tree():
    """The click command of ``seacam``, every group and command of it set to answer a
    missing argument with a usage error, not with its help text (which rich would print
    before the one line)."""
    root = typer.main.get_command(app)
    stack = [root]
    while stack:
        node = stack.pop()
        node.no_args_is_help = False
        stack.extend(getattr(node, "commands", {}).values())
    return root


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return its exit code.

    0: done; 2: bad input or a usage error (one line ``seacam: error: ...`` on stderr
    naming the option, file field or command); 130: interrupted (Ctrl-C). Library
    warnings are held back while the command runs: after a success they follow the output
    as ``seacam: warning:`` lines (deprecation notices, meant for developers, are not
    shown), after an error only the error line is printed; a RuntimeWarning raised in
    seacam's own code (an overflow, a NaN) is an error.
    """
    args = sys.argv[1:] if argv is None else [str(a) for a in argv]
    command = command_tree()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for developers_only in (DeprecationWarning, PendingDeprecationWarning, ImportWarning, ResourceWarning):
            warnings.simplefilter("ignore", developers_only)  # about libraries' futures, not the user's run
        warnings.filterwarnings("error", category=RuntimeWarning, module=r"seacam(\.|$)")
        code, message = _run(command, args)
    if message is not None:
        click.echo(f"seacam: {message}", err=True)
    elif code == 0:
        for text in dict.fromkeys(f"{w.category.__name__}: {_one_line(w.message)}" for w in caught):
            click.echo(f"seacam: warning: {text}", err=True)
    return code


def _run(command, args: list[str]) -> tuple[int, str | None]:
    """(exit code, the one line to print or None)."""
    try:
        with command.make_context("seacam", respell(command, args)) as ctx:
            command.invoke(ctx)
    except SeacamError as error:
        return 2, f"error: {_one_line(error)}"
    except _CLICK_ERRORS as error:
        return 2, f"error: {_usage_message(error)}"
    except _EXITS as done:
        return int(getattr(done, "exit_code", 0) or 0), None
    except KeyboardInterrupt:
        return 130, "interrupted"
    except _ABORTS:
        return 130, "interrupted"
    except RuntimeWarning as warning:  # raised by the filter above, from seacam's own code
        return 2, f"error: a computation left the range of numbers ({_one_line(warning)}); an input is out of range"
    except MemoryError:
        return 2, "error: the inputs need more memory than this machine has; use a coarser grid or fewer items"
    except BrokenPipeError:  # the reader of stdout went away (| head)
        return 1, None
    except OSError as error:
        if error.errno == errno.EPIPE:
            return 1, None
        name = error.filename if error.filename is not None else "file"
        return 2, f"error: {name}: {_one_line(error.strerror or error)}"
    return 0, None


if __name__ == "__main__":
    sys.exit(main())
