"""`quadmpc` command line: the tools layer's entry point. Each command lives in its own
module; this one only assembles the group."""
from __future__ import annotations

import click

import quadmpc

from .campaign_cmd import campaign
from .codegen_cmd import codegen
from .experiments import experiments
from .sim_cmd import sim


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(quadmpc.__version__, prog_name="quadmpc")
def main() -> None:
    """quadmpc: code-generated jerk MPC path following for quadrotors."""


@main.command(context_settings={"ignore_unknown_options": True, "help_option_names": []})
@click.argument("args", nargs=-1, type=click.UNPROCESSED)
def bench(args):
    """Solver benchmark (`quadmpc bench --help` lists its options)."""
    from .bench.run import main as bench_main

    raise SystemExit(bench_main(list(args), prog="quadmpc bench"))


main.add_command(sim)
main.add_command(experiments)
main.add_command(campaign)
main.add_command(codegen)

if __name__ == "__main__":
    main()
