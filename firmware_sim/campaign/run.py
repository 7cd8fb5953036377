"""Running a campaign: one flight from its spec, and many on a backend (in this process, the
standard library's process pool, or a Dask cluster: campaign.dask_backend). A flight is a pure
function of (settings, index), so the records do not depend on the backend, the number of
workers or the order in which flights finish."""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass

from quadmpc.vehicle import Vehicle

from ..closed_loop import fly_path
from ..quadrotor import SensorNoise, Wind
from ..scenarios import NOISE_STD, airframe, plant_params
from .records import CAPTURE_M, RESULT_COLUMNS, record_from_flight, spec_fields
from .specs import AIRFRAMES, CUSTOM_AIRFRAME, FlightSpec, build_path, flight_spec, start_position


@dataclass(frozen=True)
class Settings:
    seed: int = 0
    duration: float = 30.0
    L: float = 5.0
    precision: str = "float32"
    #: quadmpc.Vehicle.to_dict() that every flight flies (airframe "custom"); None = each
    #: flight flies the vehicle limits of its own airframe (specs.airframe_of)
    vehicle: dict | None = None
    cost: str | None = None       # the packaged drop's cost; None = the Controller default
    capture_m: float = CAPTURE_M
    instance: str | None = None   # directory of a drop (quadmpc codegen); None = packaged
    airframes: tuple = AIRFRAMES  # names of scenarios.AIRFRAMES, assigned round-robin


def instance_of(settings: Settings):
    """The drop's Instance (each worker binds it once, from the content-hash cache)."""
    if settings.instance is None:
        return None
    import quadmpc

    return quadmpc.load(settings.instance, settings.cost)   # the cost picks one of its costs


def spec_of(settings: Settings, index: int) -> FlightSpec:
    return flight_spec(settings.seed, index, settings.L, settings.airframes, settings.vehicle)


def vehicle_of(spec: FlightSpec, settings: Settings) -> Vehicle:
    """The controller's Vehicle of one flight: its airframe's limits (or the given vehicle)."""
    if spec.airframe == CUSTOM_AIRFRAME:
        return Vehicle.from_dict(settings.vehicle)
    return airframe(spec.airframe)[0]


def simulate(spec: FlightSpec, settings: Settings):
    """Fly one spec; returns (closed_loop.Flight, path)."""
    vehicle = vehicle_of(spec, settings)
    path = build_path(spec.kind, spec.path)
    start = start_position(spec, path)
    h = math.radians(spec.wind_heading_deg)
    wind = Wind(mean=(spec.wind_mean_mps * math.cos(h), spec.wind_mean_mps * math.sin(h), 0.0),
                gust_std=spec.gust_std_mps, gust_tau=spec.gust_tau_s, seed=spec.wind_seed)
    ps, vs, as_ = (spec.noise_scale * x for x in NOISE_STD)
    noise = SensorNoise(pos_std=ps, vel_std=vs, acc_std=as_, seed=spec.noise_seed)
    # the plant: the airframe's limits with the flight's own lag, drag and thrust scale
    params = plant_params(vehicle, rate_lag_tau=spec.rate_lag_tau_s,
                          thrust_scale=spec.thrust_scale, drag_coeff=spec.drag_coeff)
    flight = fly_path(path, vehicle, start, L=settings.L, duration=settings.duration,
                      precision=settings.precision, cost=settings.cost,
                      instance=instance_of(settings), wind=wind, noise=noise, params=params)
    return flight, path


def fly_record(settings: Settings, index: int):
    """(record, Flight or None) for flight `index`. Never raises: an exception inside the
    flight becomes a record with `error` set (counted as diverged and as a failure)."""
    spec = spec_of(settings, index)
    wall0 = time.perf_counter()
    try:
        flight, _ = simulate(spec, settings)
        return record_from_flight(spec, flight, vehicle_of(spec, settings), settings.L,
                                  settings.capture_m), flight
    except Exception as exc:  # noqa: BLE001 - a campaign must survive any single flight
        rec = {c: None for c in RESULT_COLUMNS}
        rec.update(spec_fields(spec, vehicle_of(spec, settings)))
        rec.update(captured=False, diverged=True, path_completed=False,
                   error=f"{type(exc).__name__}: {exc}",
                   wall_time_s=time.perf_counter() - wall0)
        return rec, None


def run_flight(task) -> dict:
    """Worker entry point: task = (Settings, index) -> record."""
    settings, index = task
    return fly_record(settings, index)[0]


# --------------------------------------------------------------------------- backends

def _serial(tasks):
    for t in tasks:
        yield run_flight(t)


def _process_pool(tasks, workers: int):
    import multiprocessing as mp

    # small chunks: progress moves and the two cores stay balanced at the tail
    chunk = max(1, min(8, len(tasks) // (workers * 16)))
    with mp.get_context().Pool(workers) as pool:
        yield from pool.imap_unordered(run_flight, tasks, chunksize=chunk)


def run_campaign(settings: Settings, flights: int, workers: int | None = None,
                 progress=None, indices=None, client=None, on_record=None):
    """Run flights 0..flights-1 (or ``indices``); returns (records sorted by index, wall s).

    Backend: ``client`` (a dask.distributed Client: campaign.dask_backend), else a process
    pool of ``workers`` (default os.cpu_count()), else, for one worker, this process.
    ``progress``: an object with ``update(n)`` (e.g. a tqdm bar), told of each finished flight.
    ``on_record(rec)``: called with each record as it arrives (e.g. a Checkpoint's append)."""
    # import the simulation (and the compiled controller) once, before forking: every worker
    # then flies the same loaded code, even if the sources or the extension change meanwhile
    from .. import closed_loop  # noqa: F401

    idx = list(range(int(flights))) if indices is None else [int(i) for i in indices]
    tasks = [(settings, i) for i in idx]
    wall0 = time.perf_counter()
    if client is not None:
        from .dask_backend import dask_records

        stream = dask_records(client, tasks, run_flight)
    else:
        workers = max(1, int(workers or os.cpu_count() or 1))
        stream = (_serial(tasks) if workers == 1 or len(tasks) <= 1
                  else _process_pool(tasks, workers))
    records = []
    for rec in stream:
        records.append(rec)
        if on_record is not None:
            on_record(rec)
        if progress is not None:
            progress.update(1)
    wall = time.perf_counter() - wall0
    records.sort(key=lambda r: r["index"])
    return records, wall
