"""`quadmpc campaign`: a seeded robustness campaign of closed-loop flights (docs/campaign.md)."""
from __future__ import annotations

import contextlib
import json
import os
import shlex
import sys
from pathlib import Path

import click

from firmware_sim.campaign.specs import AIRFRAMES

from . import validate as val
from .outputs import OutDir, RunOutput

#: the files a finished campaign writes beside records.jsonl (staged, moved in together)
OUTPUTS = ("flights.csv", "campaign.json", "campaign.md", "crosstrack_hist.png",
           "capture_time.png", "status_counts.png", "airframes.png")

#: a campaign's flights are indices into one seeded sequence; beyond a million the records
#: file and the aggregation (kept in memory) stop being a sensible unit of work
MAX_FLIGHTS = 1_000_000
#: local worker processes per core: more only adds memory and start-up (a flight is
#: CPU-bound); --workers beyond min(flights to fly, cores x this) is clamped, with a note
WORKERS_PER_CORE = 4
#: the address schemes of a Dask scheduler
SCHEDULER_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx", "inproc")


def scheduler_address(text: str | None) -> str | None:
    """``--scheduler``: None, "local", or a Dask address [SCHEME://]HOST:PORT (SCHEME one of
    SCHEDULER_SCHEMES, PORT 1..65535); anything else a usage error before any work."""
    import re

    if text is None or text == "local":
        return text
    m = re.fullmatch(r"(?:([a-z]+)://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):([0-9]{1,5})",
                     text)
    hint = "'--scheduler'"
    if m is None:
        raise click.BadParameter(f"{text!r} is not a scheduler address: give 'local' or "
                                 "[SCHEME://]HOST:PORT, e.g. tcp://host:8786", param_hint=hint)
    scheme, _, port = m.groups()
    if scheme is not None and scheme not in SCHEDULER_SCHEMES:
        raise click.BadParameter(f"{text!r}: unknown scheme {scheme!r} (one of "
                                 f"{', '.join(SCHEDULER_SCHEMES)})", param_hint=hint)
    if not 1 <= int(port) <= 65535:
        raise click.BadParameter(f"{text!r}: port {int(port)} is outside 1..65535",
                                 param_hint=hint)
    return text


def worker_count(requested: int | None, flights: int) -> int:
    """The local pool's size: ``requested`` (default: the cores), at most
    min(flights to fly, cores x WORKERS_PER_CORE), at least 1; a clamp is said on stderr."""
    cores = os.cpu_count() or 1
    cap = max(1, min(flights, cores * WORKERS_PER_CORE))
    n = requested if requested is not None else cores
    if n > cap:
        if requested is not None:
            click.echo(f"note: --workers {requested} clamped to {cap} (at most the {flights} "
                       f"flight(s) to fly and {WORKERS_PER_CORE} per core of {cores})",
                       err=True)
        n = cap
    return max(1, n)


def check_flight_options(vehicle, airframes, lookahead, precision, cost, inst) -> None:
    """Every flight's controller options through the checks `sim` makes: a Controller of
    each vehicle the campaign flies (--vehicle, else each airframe's limits) with
    --lookahead, --precision, --cost and --instance, on the report's circle. A vehicle the
    precision cannot represent (omega_max 1e300 or v_max_xy 5e38 in float32) or a lookahead
    outside the guidance's range is a usage error naming the option, before any flight."""
    from firmware_sim import scenarios

    path, start = scenarios.report_path("circle")
    vehicles = ([("--vehicle", vehicle)] if vehicle is not None else
                [("--airframe", scenarios.airframe(a)[0]) for a in airframes])
    for option, veh in vehicles:
        val.controller({"vehicle": option}, vehicle=veh, path=path, lookahead=lookahead,
                       precision=precision, cost=cost, instance=inst, initial_position=start)


def _one_flight(index: int, spec, rec: dict) -> str:
    """The one-line summary of a flight re-run with --only."""
    violations = (rec["thrust_limit_violations"] or 0) + (rec["rate_limit_violations"] or 0)
    return (f"flight {index} ({spec.airframe}, {spec.kind}/{spec.variant}): captured "
            f"{rec['captured']} at {rec['capture_time_s']} s, cross-track rms "
            f"{rec['cross_track_rms_m']} max {rec['cross_track_max_m']} m, diverged "
            f"{rec['diverged']}, NaN {rec['nan_count']}, limit violations {violations}, "
            f"INVALID_INPUT steps {rec['status_INVALID_INPUT']}"
            + (f", ERROR {rec['error']}" if rec["error"] else ""))


@click.command()
@click.option("--flights", type=click.IntRange(min=1, max=MAX_FLIGHTS), default=1000,
              show_default=True,
              help="number of flights (indices 0..N-1)")
@click.option("--seed", type=val.SEED, default=0, show_default=True,
              help="campaign seed; flight i depends only on (seed, i)")
@click.option("--duration", type=val.positive("s", max=val.MAX_DURATION_S), default=30.0,
              show_default=True, help="simulated seconds per flight, at least one control "
              "step (open paths stop early once hovering at the end)")
@click.option("--lookahead", type=val.positive("m"), default=5.0, show_default=True,
              help="NLGL L, m (starts are up to L off the path; diverged = cross-track > 3 L)")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="worker processes of the local pool or of --scheduler local  [default: "
                   "os.cpu_count()]")
@click.option("--scheduler", default=None, metavar="ADDRESS|local",
              help="fly on a Dask cluster: the scheduler at ADDRESS (e.g. tcp://host:8786), or "
                   "'local' for a LocalCluster of --workers processes (needs the 'distributed' "
                   "extra)  [default: the standard library's process pool]")
@click.option("--resume", is_flag=True,
              help="keep the flights already in --out's records.jsonl (same settings and "
                   "controller) and fly only the missing indices")
@click.option("--airframe", "airframes", multiple=True, type=click.Choice(AIRFRAMES),
              help="fly only these airframes (repeatable; round-robin over them)  [default: "
                   "all of " + ", ".join(AIRFRAMES) + "]")
@click.option("--capture", "capture_m", type=val.positive("m"), default=1.0, show_default=True,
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
              path_type=Path), help="vehicle JSON (quadmpc.Vehicle fields) that every flight "
              "flies instead of its airframe's limits (airframe 'custom')")
@click.option("--out", type=OutDir(),
              default=Path("out/campaign"), show_default=True, help="output directory")
@click.option("--fail-on-divergence", is_flag=True,
              help="also exit non-zero if any flight diverged")
@click.option("--quiet", is_flag=True, help="no progress bar")
def campaign(flights, seed, duration, lookahead, workers, scheduler, resume, airframes,
             capture_m, only, precision, cost, instance_dir, vehicle_file, out,
             fail_on_divergence, quiet):
    """Seeded robustness campaign: airframes (each flight flies its own airframe's limits),
    random paths (line, circle, sine, open/closed polylines, figure-eight/Lissajous), starts
    up to L off the path, wind gusts, sensor noise, rate-loop lag, drag and thrust scale.
    Writes flights.csv, campaign.json, campaign.md, records.jsonl and plots to --out.

    Exit status 1 if any flight produced a NaN, commanded thrust/rate outside the vehicle
    limits, had an INVALID_INPUT step, or raised an exception (and, with
    --fail-on-divergence, if any diverged)."""
    import numpy as np
    from tqdm import tqdm

    from quadmpc.instance import packaged

    from firmware_sim import campaign as cp

    from .campaign_plots import plots
    from .sim_cmd import load_instance

    # every option is checked here, before any worker starts (docs/reliability.md)
    veh = val.vehicle_file(vehicle_file)
    vehicle = veh.to_dict() if veh is not None else None
    inst = load_instance(instance_dir, cost)    # a bad drop fails here, not in every worker
    val.duration_steps(duration, inst.dt if inst is not None else packaged(cost or "smooth").dt)
    if vehicle is not None and airframes:
        raise click.UsageError("--vehicle and --airframe are exclusive: --vehicle flies every "
                               "flight with its own limits")
    check_flight_options(veh, tuple(airframes) or AIRFRAMES, lookahead, precision, cost, inst)
    scheduler = scheduler_address(scheduler)
    remote = scheduler is not None and scheduler != "local"
    if remote and workers is not None:
        raise click.UsageError("--workers sizes the local pool or --scheduler local; a "
                               "scheduler at an address has the workers it has")
    settings = cp.Settings(seed=seed, duration=duration, L=lookahead, precision=precision,
                           vehicle=vehicle, cost=cost, capture_m=capture_m,
                           instance=str(instance_dir.resolve()) if instance_dir else None,
                           airframes=tuple(airframes) or AIRFRAMES)
    # --out is checked before any flight; records.jsonl is appended in place (it is what
    # --resume reads), the summary files are staged and moved in together at the end
    from firmware_sim.campaign import checkpoint

    names = ((f"flight_{only}.json", f"trajectory_{only}.csv") if only is not None
             else OUTPUTS)
    with RunOutput(out, expected=names, in_place=() if only is not None
                   else (checkpoint.NAME,)) as staged:
        if only is not None:
            spec = cp.spec_of(settings, only)
            rec, flight = cp.fly_record(settings, only)
            if flight is not None:
                from firmware_sim.closed_loop import COLUMNS

                np.savetxt(staged.path(f"trajectory_{only}.csv"), flight.rows, delimiter=",",
                           header=",".join(COLUMNS), comments="", fmt="%.9g")
            doc = {"settings": {"seed": seed, "duration_s": duration, "lookahead_m": lookahead,
                                "precision": precision, "cost": cost, "capture_m": capture_m,
                                "vehicle": vehicle, "airframes": list(settings.airframes)},
                   "spec": cp.spec_dict(spec), "record": rec}
            staged.path(f"flight_{only}.json").write_text(json.dumps(doc, indent=2) + "\n")
            staged.commit()
            click.echo(cp.csv_text([rec]), nl=False)
            click.echo(_one_flight(only, spec, rec))
            click.echo(f"wrote {out / f'flight_{only}.json'}")
            bad = (rec["error"] or rec["nan_count"] or rec["thrust_limit_violations"]
                   or rec["rate_limit_violations"] or rec["invalid_input"]
                   or (fail_on_divergence and rec["diverged"]))
            sys.exit(1 if bad else 0)

        source = cp.controller_source()
        ckpt = out / checkpoint.NAME
        try:
            done = (checkpoint.load(ckpt, settings, source,
                                    warn=lambda m: click.echo(f"warning: {m}", err=True))
                    if resume else {})
        except ValueError as exc:
            raise click.UsageError(f"--resume: {exc}") from None
        done = {i: r for i, r in done.items() if i < flights}
        todo = [i for i in range(flights) if i not in done]
        if resume:
            click.echo(f"resuming: {len(done)} of {flights} flights already in {ckpt}, "
                       f"{len(todo)} to fly", err=True)
        if not remote:
            workers = worker_count(workers, len(todo))
        if scheduler is None:
            backend = "process pool"
            cluster = contextlib.nullcontext(None)
        else:
            from firmware_sim.campaign import dask_backend

            backend = f"dask {'LocalCluster' if scheduler == 'local' else scheduler}"
            cluster = dask_backend.connect(scheduler, workers)
        try:
            # the cluster first: a scheduler that cannot be reached leaves no records.jsonl
            with cluster as client, \
                    checkpoint.Checkpoint(ckpt, settings, source, resume=resume) as ck, \
                    tqdm(total=flights, initial=len(done), desc="campaign", unit="flight",
                         disable=quiet, smoothing=0.05) as bar:
                if client is not None:
                    workers = dask_backend.threads(client)
                new, wall = cp.run_campaign(settings, flights, workers=workers, progress=bar,
                                            indices=todo, client=client, on_record=ck.append)
        except KeyboardInterrupt:
            click.echo(f"\ninterrupted: the flights flown so far are in {ckpt}; run the same "
                       "command with --resume to fly the rest", err=True)
            sys.exit(130)
        except Exception as exc:      # noqa: BLE001 - a cluster fails in many ways
            if scheduler is None or isinstance(exc, click.ClickException):
                raise
            kept = (f"the flights flown so far are in {ckpt}: --resume continues"
                    if ckpt.exists() else "nothing was flown")
            raise click.ClickException(f"--scheduler {scheduler}: {type(exc).__name__}: "
                                       f"{' '.join(str(exc).split())} ({kept})") from None
        records = sorted([*done.values(), *new], key=lambda r: r["index"])
        command = (f"quadmpc campaign --flights {flights} --seed {seed} --duration {duration:g} "
                   f"--lookahead {lookahead:g}"
                   + (f" --workers {workers}" if not remote else "")
                   + (f" --scheduler {shlex.quote(scheduler)}" if scheduler else "")
                   + "".join(f" --airframe {a}" for a in airframes)
                   + f" --precision {precision}"
                   + (f" --cost {cost}" if cost else "")
                   + (f" --capture {capture_m:g}" if capture_m != 1.0 else "")
                   + (f" --vehicle {shlex.quote(str(vehicle_file))}" if vehicle_file else "")
                   + (f" --instance {shlex.quote(str(instance_dir))}" if instance_dir else "")
                   + f" --out {shlex.quote(str(out))}")
        agg = cp.aggregate(records, settings, wall, workers, command=command, backend=backend,
                           flown=len(new), source=source)
        cp.write_outputs(records, agg, staged.staging)
        plots(records, staged.staging, capture_m)
        files = staged.commit() + [ckpt]
        click.echo(cp.markdown(agg), nl=False)
        click.echo("wrote " + ", ".join(str(f) for f in files))
        failed = agg["failed"] or (fail_on_divergence and agg["all"]["diverged"] > 0)
        sys.exit(1 if failed else 0)
