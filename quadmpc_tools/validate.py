"""The one validation layer of the `quadmpc` commands (docs/reliability.md).

Every input a command takes passes through here before any work is done:

* options: ``Real`` (finite, strict decimal syntax, bounded), ``SEED``, the upper bounds of
  durations and disturbances below;
* files: ``vehicle_file`` (JSON), ``waypoints_file`` (CSV), ``instance_dir`` (a drop);
* the Python API behind them: a ``ValueError`` of the runtime (``Vehicle``, ``paths``,
  ``Controller``, the plant) becomes a ``click.BadParameter`` naming the option it came from.

The runtime does the checking itself (it must, for its Python API users); this layer only
maps its messages to the option, file, row and field a user typed, so that every user error
exits with status 2 and a one-line message, never a traceback. A run that starts but cannot
complete raises ``RunIncomplete`` (exit status 1) after its outputs are written.
"""
from __future__ import annotations

import math
import os
from pathlib import Path

import click

from quadmpc.paths import parse_number

#: simulated seconds per flight: rows are kept in memory (about 0.3 kB per control step), so
#: an absurd duration would grow memory for hours instead of failing at once
MAX_DURATION_S = 3600.0
#: wind: gust standard deviation and each mean component, m/s (a storm is ~30 m/s)
MAX_WIND_MPS = 50.0
#: model mismatch of the plant: achieved / commanded thrust
THRUST_SCALE_RANGE = (0.1, 10.0)
#: body-rate lag time constant, s, and linear drag, 1/s
MAX_RATE_LAG_S = 1.0
MAX_DRAG = 10.0
#: seeds: numpy's generators take any non-negative int; 32 bits keep them printable
SEED = click.IntRange(min=0, max=2**32 - 1)


class RunIncomplete(click.ClickException):
    """A run that started but could not complete (the state left the guidance range, the
    plant diverged, steps were refused): exit status 1 and a one-line reason, after the
    outputs it has were written and marked."""

    exit_code = 1


class Real(click.ParamType):
    """A finite real number in strict decimal syntax (no ``1_000``, no ``nan``/``inf``),
    optionally bounded; the message names the option and the accepted range."""

    name = "float"

    def __init__(self, min: float | None = None, max: float | None = None,
                 min_open: bool = False, max_open: bool = False, unit: str = ""):
        self.min, self.max, self.min_open, self.max_open, self.unit = (min, max, min_open,
                                                                       max_open, unit)

    def describe(self) -> str:
        lo = "-inf" if self.min is None else f"{self.min:g}"
        hi = "inf" if self.max is None else f"{self.max:g}"
        left = "(" if self.min_open or self.min is None else "["
        right = ")" if self.max_open or self.max is None else "]"
        return f"{left}{lo}, {hi}{right}" + (f" {self.unit}" if self.unit else "")

    def convert(self, value, param, ctx):
        if isinstance(value, bool):
            self.fail(f"{value!r} is not a number", param, ctx)
        if isinstance(value, (int, float)):
            x = float(value)
        else:
            try:
                x = parse_number(str(value))
            except ValueError as exc:
                self.fail(str(exc), param, ctx)
        if not math.isfinite(x):
            self.fail(f"must be a finite number, got {value!r}", param, ctx)
        low = self.min is not None and (x <= self.min if self.min_open else x < self.min)
        high = self.max is not None and (x >= self.max if self.max_open else x > self.max)
        if low or high:
            self.fail(f"must be in {self.describe()}, got {x:g}", param, ctx)
        return x

    def get_metavar(self, param, ctx=None):     # click >= 8.2 passes ctx
        return "FLOAT"


def positive(unit: str = "", max: float | None = None) -> Real:
    return Real(min=0.0, min_open=True, max=max, unit=unit)


def nonnegative(unit: str = "", max: float | None = None) -> Real:
    return Real(min=0.0, max=max, unit=unit)


# ---- durations and counts ----------------------------------------------------------------

def duration_steps(duration: float, dt: float, option: str = "--duration",
                   maximum: float = MAX_DURATION_S) -> int:
    """Control steps of a flight of ``duration`` s at ``dt``: at least one, at most
    ``maximum`` s."""
    if not (math.isfinite(duration) and duration >= dt):
        raise click.BadParameter(f"must be finite and at least one control step ({dt:g} s), "
                                 f"got {duration:g}", param_hint=f"'{option}'")
    if duration > maximum:
        raise click.BadParameter(f"must be at most {maximum:g} s (flights are kept in "
                                 f"memory), got {duration:g}", param_hint=f"'{option}'")
    return int(round(duration / dt))


# ---- files ---------------------------------------------------------------------------------

def bad(option: str, exc: Exception) -> click.BadParameter:
    """A runtime ValueError as a usage error naming ``option`` (one line, exit status 2)."""
    return click.BadParameter(" ".join(str(exc).split()), param_hint=f"'{option}'")


def vehicle_file(path: Path | None, option: str = "--vehicle"):
    """The Vehicle of a JSON file (docs: `quadmpc sim --help`), or None without a file."""
    from quadmpc import Vehicle

    if path is None:
        return None
    try:
        return Vehicle.from_json(path)
    except ValueError as exc:
        raise bad(option, exc) from None


def waypoints_file(path: Path, option: str = "--waypoints"):
    """The Polyline of a waypoint CSV (header x,y,z)."""
    import warnings

    from quadmpc import paths

    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            poly = paths.load_waypoints_csv(path)
    except ValueError as exc:
        raise bad(option, exc) from None
    for w in caught:
        click.echo(f"note: {w.message}", err=True)
    return poly


def path_for(path, precision: str, option: str, L: float | None = None,
             source: str | os.PathLike | None = None):
    """``path`` if the C guidance of ``precision`` accepts its sizes and, with the lookahead
    ``L``, its whole extent padded by L (float32 accepts less than float64: docs/guidance.md,
    "Accepted sizes"), else a usage error naming ``option`` (and ``source``, the file the
    path was read from)."""
    from quadmpc import paths

    lim = paths.guidance_limits(precision)
    if L is not None and not lim["min_size"] <= L <= lim["max_coord"]:
        L = None                  # an L the precision refuses: the Controller names --lookahead
    problem = paths.guidance_problem(path, precision, L)
    if problem:
        where = f"{os.fspath(source)}: " if source is not None else ""
        raise click.BadParameter(where + problem, param_hint=f"'{option}'")
    return path


def instance_dir(directory: Path | None, cost: str | None, option: str = "--instance"):
    """The drop of ``--instance`` (None: the packaged drop), ``cost`` choosing among its
    costs (a ``--packaged`` copy holds two)."""
    if directory is None:
        return None
    import quadmpc

    try:
        return quadmpc.load(directory, cost)       # --cost picks one of a drop's costs
    except quadmpc.ArgumentError as exc:
        if exc.argument == "cost":
            raise bad("--cost", exc) from None
        raise bad(option, exc) from None
    except RuntimeError as exc:                    # no compiler, an unwritable cache: exit 1
        raise click.ClickException(" ".join(str(exc).split())) from None
    except (ValueError, OSError) as exc:
        raise bad(option, exc) from None


#: which option a Controller argument comes from (``ArgumentError.argument`` -> option)
_CONTROLLER_ARGUMENT = {"lookahead": "--lookahead", "L": "--lookahead", "vehicle": "--vehicle",
                        "path": "--path", "initial_position": "--path", "yaw_mode": "--yaw-mode",
                        "precision": "--precision", "cost": "--cost",
                        "instance": "--instance"}


def controller(options: dict[str, str] | None = None, **kwargs):
    """quadmpc.Controller(**kwargs), its ArgumentError as a usage error naming the option
    the refused argument came from (``options``: argument -> option, ahead of the defaults
    above)."""
    from quadmpc import ArgumentError, Controller

    try:
        return Controller(**kwargs)
    except ArgumentError as exc:
        option = {**_CONTROLLER_ARGUMENT, **(options or {})}.get(exc.argument)
        raise (bad(option, exc) if option else click.BadParameter(str(exc))) from None
