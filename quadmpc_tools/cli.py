"""`quadmpc` command line: the tools layer's entry point. Each command lives in its own
module; this one only assembles the group."""
from __future__ import annotations

import click

import quadmpc

from .campaign_cmd import campaign
from .codegen_cmd import codegen
from .experiments import experiments
from .sim_cmd import sim


class _Group(click.Group):
    """The `quadmpc` group: an OSError that escapes a command (a disk that fills up while a
    run writes its staged files, a file that vanished) ends it with a one-line message and
    exit status 1 instead of a traceback; so does an ArgumentError of the runtime that no
    option maps (a file read that fails or exceeds its bound). User errors are click usage errors (status 2);
    a run that could not complete raises validate.RunIncomplete (status 1)."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except OSError as exc:
            where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
            raise click.ClickException(f"{exc.strerror or exc}{where}") from None
        except quadmpc.ArgumentError as exc:     # refused by the runtime, not mapped to an
            raise click.ClickException(" ".join(str(exc).split())) from None   # option


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(quadmpc.__version__, prog_name="quadmpc")
def main() -> None:
    """quadmpc: code-generated jerk MPC path following for quadrotors."""


@main.command(context_settings={"ignore_unknown_options": True, "help_option_names": []})
@click.argument("args", nargs=-1, type=click.UNPROCESSED)
def bench(args):
    """Solver benchmark (`quadmpc bench --help` lists its options)."""
    from .bench.run import main as bench_main

    raise SystemExit(bench_main(list(args), prog="quadmpc bench"))


@main.command(context_settings={"ignore_unknown_options": True, "help_option_names": []})
@click.argument("args", nargs=-1, type=click.UNPROCESSED)
def peers(args):
    """quadmpc and RotorPy's SE3Control side by side (`quadmpc peers --help`)."""
    from .flight_peers.run import main as peers_main

    raise SystemExit(peers_main(list(args), prog="quadmpc peers"))


@main.command("flight-figures",
              context_settings={"ignore_unknown_options": True, "help_option_names": []})
@click.argument("args", nargs=-1, type=click.UNPROCESSED)
def flight_figures(args):
    """The simulator's flight figures of docs/flight.md §6 (`quadmpc flight-figures --help`)."""
    from .flight_figures.run import main as figures_main

    raise SystemExit(figures_main(list(args), prog="quadmpc flight-figures"))


main.add_command(sim)
main.add_command(experiments)
main.add_command(campaign)
main.add_command(codegen)

if __name__ == "__main__":
    main()
