"""The simulator's flight figures: the flights behind docs/flight.md §6 flown as the tests fly
them, written as one stamped table (docs/measured/flight_figures.md and .json).

    python -m quadmpc_tools.flight_figures [--out DIR] [--quick] [--only SECTION ...]

Modules: ``sections`` (the flights and the figures of each table), ``run`` (the command line,
the stamp and the writing)."""
