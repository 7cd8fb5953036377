"""`quadmpc` command line: `quadmpc sim` (closed-loop flight with plots), `quadmpc bench`.

The CLI is the composition root: it is the one place in quadmpc/ that imports the simulator
in firmware_sim/ (lazily), so the runtime library itself never depends on the simulation.
"""
from __future__ import annotations

from pathlib import Path

import click
import numpy as np

PATHS = ("line", "circle", "sine", "waypoints")


def build_path(kind: str, radius: float, waypoints: Path | None, altitude: float):
    from . import paths

    if kind == "line":
        return paths.Line((0.0, 0.0, altitude), (1.0, 0.0, 0.0), 60.0), (0.0, 3.0, altitude)
    if kind == "circle":
        return paths.Circle((0.0, 0.0, altitude), radius), (radius - 5.0, 0.0, altitude)
    if kind == "sine":
        return (paths.Sine((0.0, 0.0, altitude), (1.0, 0.0, 0.0), 5.0, 40.0, 120.0),
                (0.0, -3.0, altitude))
    if waypoints is None:
        raise click.BadParameter("--path waypoints needs --waypoints FILE.csv")
    try:
        poly = paths.load_waypoints_csv(waypoints)
    except ValueError as exc:
        raise click.BadParameter(str(exc)) from None
    start = np.asarray(poly.point_at(0.0)) + np.array([0.0, 2.0, 0.0])
    return poly, tuple(start)


@click.group()
def main() -> None:
    """quadmpc: code-generated jerk MPC path following for quadrotors."""


@main.command()
@click.option("--path", "kind", type=click.Choice(PATHS), default="circle", show_default=True)
@click.option("--waypoints", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("--radius", type=float, default=50.0, show_default=True, help="circle radius, m")
@click.option("--lookahead", type=float, default=5.0, show_default=True, help="NLGL L, m")
@click.option("--duration", type=float, default=60.0, show_default=True, help="s")
@click.option("--wind", type=float, default=0.0, show_default=True, help="gust std, m/s")
@click.option("--wind-mean", type=(float, float, float), default=(0.0, 0.0, 0.0),
              show_default=True, help="mean wind velocity, m/s (x y z)")
@click.option("--thrust-scale", type=float, default=1.0, show_default=True,
              help="model mismatch: achieved thrust / commanded")
@click.option("--rate-lag", type=float, default=0.0, show_default=True,
              help="model mismatch: body-rate lag time constant, s")
@click.option("--noise/--no-noise", default=True, show_default=True,
              help="state-estimate noise (0.01 m, 0.02 m/s, 0.05 m/s^2 std)")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True)
@click.option("--precision", type=click.Choice(["float32", "float64"]), default="float32",
              show_default=True, help="solver instance (float32 is what flies)")
@click.option("--cost", type=click.Choice(["smooth", "report"]), default="smooth",
              show_default=True, help="report: the report's cost exactly; smooth: plus a small "
              "jerk weight (no acceleration chatter at velocity bounds)")
@click.option("--vehicle", "vehicle_file", type=click.Path(exists=True, dir_okay=False,
              path_type=Path), help="vehicle JSON (quadmpc.Vehicle fields)")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=Path("out"),
              show_default=True)
def sim(kind, waypoints, radius, lookahead, duration, wind, wind_mean, thrust_scale, rate_lag,
        noise, seed, precision, cost, vehicle_file, out):
    """Fly one path with the C flight step; write trajectory.csv, summary.json and plots."""
    from tqdm import tqdm

    from firmware_sim.closed_loop import fly
    from firmware_sim.quadrotor import QuadrotorParams, SensorNoise, Wind

    from .report import save_flight
    from .vehicle import Vehicle

    if not (np.isfinite(duration) and duration >= 0.08):
        raise click.BadParameter(f"--duration must be finite and at least one control step "
                                 f"(0.08 s), got {duration}")
    if not (np.isfinite(radius) and radius > 0):
        raise click.BadParameter(f"--radius must be > 0, got {radius}")
    if not (np.isfinite(lookahead) and lookahead > 0):
        raise click.BadParameter(f"--lookahead must be > 0, got {lookahead}")
    if not (np.isfinite(wind) and wind >= 0):
        raise click.BadParameter(f"--wind (gust std) must be finite and >= 0, got {wind}")
    try:
        vehicle = Vehicle.from_json(vehicle_file) if vehicle_file else DEFAULT_VEHICLE()
    except ValueError as exc:
        raise click.BadParameter(str(exc)) from None
    try:
        path, start = build_path(kind, radius, waypoints, 2.0)
    except ValueError as exc:      # e.g. a radius outside what the C guidance accepts
        raise click.BadParameter(f"--radius/--path: {exc}") from None
    try:
        gusts = Wind(mean=wind_mean, gust_std=wind, seed=seed) if wind > 0 or any(wind_mean) \
            else None
        params = QuadrotorParams(f_min=vehicle.f_min, f_max=vehicle.f_max,
                                 omega_max=vehicle.omega_max, g=vehicle.g,
                                 thrust_scale=thrust_scale, rate_lag_tau=rate_lag)
    except ValueError as exc:
        raise click.BadParameter(str(exc)) from None
    sensor = SensorNoise(pos_std=0.01, vel_std=0.02, acc_std=0.05, seed=seed) if noise else None
    steps = int(round(duration / 0.08))
    from .controller import LOOKAHEAD_RANGE
    if not LOOKAHEAD_RANGE[0] <= lookahead <= LOOKAHEAD_RANGE[1]:
        raise click.BadParameter(f"--lookahead must be in [{LOOKAHEAD_RANGE[0]:g}, "
                                 f"{LOOKAHEAD_RANGE[1]:g}] m, got {lookahead}")
    with tqdm(total=steps, desc=f"sim {kind}", unit="step", leave=False) as bar:
        flight = fly(path, vehicle, start, L=lookahead, duration=duration, precision=precision,
                     cost=cost, wind=gusts, noise=sensor, params=params, progress=bar)
    save_flight(flight, out, path, vehicle, f"{kind}, L = {lookahead:g} m, {cost} cost",
                path=kind, lookahead_m=lookahead, precision=precision, cost=cost, seed=seed)
    s = flight.summary
    capture = "never" if s["capture_time_s"] is None else f"{s['capture_time_s']:.2f} s"
    click.echo(f"{kind}: cross-track rms {s['cross_track_rms_m']:.3f} m, max "
               f"{s['cross_track_max_m']:.3f} m after capture at {capture}; "
               f"statuses {s['solver_status_counts']}; real-time factor "
               f"{s['real_time_factor']:.0f}x")
    click.echo(f"wrote {out / 'trajectory.csv'}, {out / 'summary.json'}, {out / 'flight.png'}")


def DEFAULT_VEHICLE():
    """The simulation's default airframe: agile enough that the 0.4 s horizon can brake
    (j_max = 63.6 m/s^3 from omega_max = 20 rad/s at f_min = 5 m/s^2); see README."""
    from .vehicle import Vehicle

    return Vehicle(f_min=5.0, f_max=20.0, omega_max=20.0, v_max_xy=3.0, v_max_z=2.0)


@main.command()
@click.option("--out", type=click.Path(file_okay=False, path_type=Path),
              default=Path("out/experiments"), show_default=True)
@click.option("--duration", type=float, default=60.0, show_default=True, help="s per flight")
@click.option("--seed", type=int, default=0, show_default=True)
def experiments(out, duration, seed):
    """The report's experiments: line, sine, circle r=50 with both costs, and a moving target."""
    from tqdm import tqdm

    from .experiments import COSTS, PATH_KINDS, run

    if not (np.isfinite(duration) and duration > 0):
        raise click.BadParameter(f"--duration must be > 0, got {duration}")
    with tqdm(total=len(PATH_KINDS) * len(COSTS) + 1, desc="experiments", leave=False) as bar:
        run(out, duration=duration, seed=seed, progress=bar)
    click.echo((out / "experiments.md").read_text())
    click.echo(f"wrote {out}/ (per-run trajectory.csv, summary.json, flight.png; compare_*.png)")


@main.command(context_settings={"ignore_unknown_options": True})
@click.argument("args", nargs=-1, type=click.UNPROCESSED)
def bench(args):
    """Solver benchmark (same options as python -m quadmpc.bench)."""
    from .bench import main as bench_main

    raise SystemExit(bench_main(list(args)))


from .campaign_cli import campaign  # noqa: E402  (registered after main exists)

main.add_command(campaign)

if __name__ == "__main__":
    main()
