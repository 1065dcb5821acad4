"""The ``contourfeed`` command line: a thin layer over the library.

Each subcommand lives in its own module in this package and defines ``command`` (a
:class:`click.Command`); :data:`COMMANDS` lists them by name (each loaded on first use). Anticipated errors
(:class:`contourfeed.errors.ContourfeedError`) print ``file:line:col: error: message`` on
stderr and exit with status 2; anything else is a bug: a short notice, the traceback only with
``--debug``, exit status 3.
"""

from __future__ import annotations

import importlib
import os
import sys

import click

from contourfeed import __version__
from contourfeed.errors import ContourfeedError

#: Subcommand name -> its module, in the order ``--help`` lists them. A module is imported only
#: when its command runs (or ``--help`` lists it), so ``parse`` never loads the solver.
COMMANDS: dict[str, str] = {
    "parse": "contourfeed.cli.parse_cmd",
    "machines": "contourfeed.cli.machines_cmd",
    "optimize": "contourfeed.cli.optimize_cmd",
    "verify": "contourfeed.cli.verify_cmd",
    "compare": "contourfeed.cli.compare_cmd",
    "batch": "contourfeed.cli.batch_cmd",
    "sweep": "contourfeed.cli.sweep_cmd",
    "demo": "contourfeed.cli.demo_cmd",
    "polar": "contourfeed.cli.polar_cmd",
    "accel-map": "contourfeed.cli.accel_map_cmd",
}

EXIT_USER_ERROR = 2
EXIT_BUG = 3
#: The reader of the standard output went away (``contourfeed parse big.ngc | head``): the
#: status a shell reports for a command ended by SIGPIPE, 128 + 13, with nothing on stderr.
EXIT_BROKEN_PIPE = 141


def _discard_stdout() -> None:
    """Point the standard output at /dev/null: its reader is gone, and the flush at exit would
    otherwise fail once more ("Exception ignored ... BrokenPipeError")."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):  # no file descriptor (a replaced sys.stdout): nothing to flush
        pass


class _ContourfeedGroup(click.Group):
    """A group that loads its commands on demand, turns our errors into one line on stderr and
    bugs into a notice."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return list(COMMANDS)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        module = COMMANDS.get(cmd_name)
        if module is None:
            return None
        command = importlib.import_module(module).command
        if command.name != cmd_name:
            raise RuntimeError(f"{module} defines the command {command.name!r}, listed as {cmd_name!r}")
        return command

    def invoke(self, ctx: click.Context) -> object:
        debug = bool(ctx.params.get("debug"))
        try:
            return super().invoke(ctx)
        except ContourfeedError as error:
            click.echo(error.format(), err=True)
            ctx.exit(EXIT_USER_ERROR)
        except (click.exceptions.Exit, click.exceptions.Abort, click.ClickException):
            raise
        except KeyboardInterrupt:
            click.echo("interrupted", err=True)
            ctx.exit(130)
        except BrokenPipeError:
            # the output's reader closed it (a pipe into head, a closed viewer): not a bug
            _discard_stdout()
            ctx.exit(EXIT_BROKEN_PIPE)
        except Exception as error:  # noqa: BLE001 - the last line of defence
            if debug:
                import traceback  # only here: 5 ms of every start-up otherwise

                traceback.print_exc()
            click.echo(
                f"contourfeed: internal error ({type(error).__name__}: {error}). This is a bug; "
                "please report it with the input and the command. Run with --debug for the traceback.",
                err=True,
            )
            ctx.exit(EXIT_BUG)
        return None


@click.group(
    cls=_ContourfeedGroup,
    context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100},
    epilog="Example: contourfeed demo --out demo_out",
)
@click.version_option(__version__, prog_name="contourfeed")
@click.option("--debug", is_flag=True, help="Show the traceback of an internal error.")
def cli(debug: bool) -> None:
    """Time-optimal contour feed for machine tools with nonlinear dynamics.

    Reads an RS274/NGC program, models the machine (default: a Hexaglide parallel kinematic
    machine) and computes the fastest feed along the programmed path that keeps every actuator
    speed and force limit.
    """


#: Set by a command after its output is written when the process may end without Python's
#: teardown: ``parse`` of a long program leaves 10^5-10^6 objects whose freeing one by one at
#: exit took a sixth of its run time (see :func:`run`).
quick_exit = False


def run() -> None:
    """The console script (and ``python -m contourfeed``): :func:`main`, then the exit.

    After a command that set :data:`quick_exit` the standard streams are flushed and the
    process ends with ``os._exit`` (no teardown; the command has closed its files); if the
    flush fails, under a profiler or tracer, or after any other command, it ends as usual
    (``sys.exit``).
    """
    status = main()
    # not under a profiler or tracer (cProfile, coverage): they write their results at exit
    if quick_exit and sys.getprofile() is None and sys.gettrace() is None:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        except BrokenPipeError:  # the listing's reader went away after the command ended
            _discard_stdout()
            os._exit(EXIT_BROKEN_PIPE)
        except Exception:  # noqa: BLE001 - the usual exit reports it
            sys.exit(status)
        os._exit(status)
    sys.exit(status)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    try:
        # With standalone_mode=False click returns ctx.exit()'s code, or the callback's value.
        result = cli.main(args=argv, prog_name="contourfeed", standalone_mode=False)
    except click.exceptions.Exit as done:
        return int(done.exit_code or 0)
    except click.ClickException as error:
        error.show()
        return EXIT_USER_ERROR
    except click.exceptions.Abort:
        click.echo("aborted", err=True)
        return 1
    return result if isinstance(result, int) else 0


if __name__ == "__main__":
    run()
