"""`quadmpc campaign`: a seeded robustness campaign of closed-loop flights (docs/campaign.md)."""
from __future__ import annotations

import json
import os
import shlex
import sys
from pathlib import Path

import click


def _positive(name: str, value: float) -> None:
    import math

    if not (math.isfinite(value) and value > 0):
        raise click.BadParameter(f"{name} must be finite and > 0, got {value}")


@click.command()
@click.option("--flights", type=click.IntRange(min=1), default=1000, show_default=True,
              help="number of flights (indices 0..N-1)")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="campaign seed; flight i depends only on (seed, i)")
@click.option("--duration", type=float, default=30.0, show_default=True,
              help="simulated seconds per flight (open paths stop early once hovering at the end)")
@click.option("--lookahead", type=float, default=5.0, show_default=True,
              help="NLGL L, m (starts are up to L off the path; diverged = cross-track > 3 L)")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="worker processes  [default: os.cpu_count()]")
@click.option("--capture", "capture_m", type=float, default=1.0, show_default=True,
              help="captured = cross-track below this (m) at some step")
@click.option("--only", "only", type=click.IntRange(min=0), default=None,
              help="re-run flight INDEX alone: print its record, write flight_INDEX.json and "
                   "trajectory_INDEX.csv")
@click.option("--precision", type=click.Choice(["float32", "float64"]), default="float32",
              show_default=True, help="solver instance (float32 is what flies)")
@click.option("--cost", type=click.Choice(["smooth", "report"]), default=None,
              help="MPC cost  [default: the Controller's, smooth]")
@click.option("--instance", "instance_dir", type=click.Path(exists=True, file_okay=False,
              path_type=Path), help="fly a drop written by `quadmpc codegen --out DIR` (its "
              "control period) instead of the packaged one")
@click.option("--vehicle", "vehicle_file", type=click.Path(exists=True, dir_okay=False,
              path_type=Path), help="vehicle JSON (quadmpc.Vehicle fields) [default: the report's airframe]")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path),
              default=Path("out/campaign"), show_default=True, help="output directory")
@click.option("--fail-on-divergence", is_flag=True,
              help="also exit non-zero if any flight diverged")
@click.option("--quiet", is_flag=True, help="no progress bar")
def campaign(flights, seed, duration, lookahead, workers, capture_m, only, precision, cost,
             instance_dir, vehicle_file, out, fail_on_divergence, quiet):
    """Seeded robustness campaign: random paths (line, circle, sine, open/closed polylines,
    figure-eight/Lissajous), starts up to L off the path, wind gusts, sensor noise and model
    mismatch. Writes flights.csv, campaign.json, campaign.md and plots to --out.

    Exit status 1 if any flight produced a NaN, commanded thrust/rate outside the vehicle
    limits, or raised an exception (and, with --fail-on-divergence, if any diverged)."""
    import numpy as np
    from tqdm import tqdm

    from quadmpc import Vehicle

    from firmware_sim import campaign as cp

    from .campaign_plots import plots
    from .sim_cmd import load_instance

    _positive("--duration", duration)
    _positive("--lookahead", lookahead)
    _positive("--capture", capture_m)
    try:
        vehicle = Vehicle.from_json(vehicle_file).to_dict() if vehicle_file else None
    except ValueError as exc:
        raise click.BadParameter(str(exc)) from None
    load_instance(instance_dir, cost)            # a bad drop fails here, not in every worker
    settings = cp.Settings(seed=seed, duration=duration, L=lookahead, precision=precision,
                           vehicle=vehicle, cost=cost, capture_m=capture_m,
                           instance=str(instance_dir.resolve()) if instance_dir else None)
    workers = workers or os.cpu_count() or 1
    out.mkdir(parents=True, exist_ok=True)

    if only is not None:
        spec = cp.flight_spec(seed, only, lookahead)
        rec, flight = cp.fly_record(settings, only)
        if flight is not None:
            from firmware_sim.closed_loop import COLUMNS

            np.savetxt(out / f"trajectory_{only}.csv", flight.rows, delimiter=",",
                       header=",".join(COLUMNS), comments="", fmt="%.9g")
        doc = {"settings": {"seed": seed, "duration_s": duration, "lookahead_m": lookahead,
                            "precision": precision, "cost": cost, "capture_m": capture_m,
                            "vehicle": vehicle},
               "spec": cp.spec_dict(spec), "record": rec}
        (out / f"flight_{only}.json").write_text(json.dumps(doc, indent=2) + "\n")
        click.echo(cp.csv_text([rec]), nl=False)
        click.echo(f"flight {only} ({spec.kind}/{spec.variant}): captured {rec['captured']} "
                   f"at {rec['capture_time_s']} s, cross-track rms {rec['cross_track_rms_m']} "
                   f"max {rec['cross_track_max_m']} m, diverged {rec['diverged']}, "
                   f"NaN {rec['nan_count']}, limit violations "
                   f"{(rec['thrust_limit_violations'] or 0) + (rec['rate_limit_violations'] or 0)}"
                   + (f", ERROR {rec['error']}" if rec["error"] else ""))
        click.echo(f"wrote {out / f'flight_{only}.json'}")
        bad = (rec["error"] or rec["nan_count"] or rec["thrust_limit_violations"]
               or rec["rate_limit_violations"] or (fail_on_divergence and rec["diverged"]))
        sys.exit(1 if bad else 0)

    with tqdm(total=flights, desc="campaign", unit="flight", disable=quiet,
              smoothing=0.05) as bar:
        records, wall = cp.run_campaign(settings, flights, workers=workers, progress=bar)
    command = (f"quadmpc campaign --flights {flights} --seed {seed} --duration {duration:g} "
               f"--lookahead {lookahead:g} --workers {workers} --precision {precision}"
               + (f" --cost {cost}" if cost else "")
               + (f" --capture {capture_m:g}" if capture_m != 1.0 else "")
               + (f" --vehicle {shlex.quote(str(vehicle_file))}" if vehicle_file else "")
               + (f" --instance {shlex.quote(str(instance_dir))}" if instance_dir else "")
               + f" --out {shlex.quote(str(out))}")
    agg = cp.aggregate(records, settings, wall, workers, command=command)
    files = cp.write_outputs(records, agg, out) + plots(records, out, capture_m)
    click.echo(cp.markdown(agg), nl=False)
    click.echo("wrote " + ", ".join(str(f) for f in files))
    failed = agg["failed"] or (fail_on_divergence and agg["all"]["diverged"] > 0)
    sys.exit(1 if failed else 0)
