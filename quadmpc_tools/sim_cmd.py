"""`quadmpc sim`: fly one path in the simulator and write trajectory.csv, summary.json and
flight.png."""
from __future__ import annotations

from pathlib import Path

import click
import numpy as np

PATHS = ("line", "circle", "sine", "waypoints")
AIRFRAME_NAMES = ("report", "agile", "crazyflie", "slow")   # firmware_sim.scenarios.AIRFRAMES


def flight_path(kind: str, radius: float, waypoints: Path | None):
    """(path, start) for the CLI's --path, as click parameter errors."""
    from quadmpc import paths

    from firmware_sim import scenarios

    if kind != "waypoints":
        try:
            return scenarios.report_path(kind, radius)
        except ValueError as exc:      # e.g. a radius outside what the C guidance accepts
            raise click.BadParameter(str(exc), param_hint="--radius") from None
    if waypoints is None:
        raise click.BadParameter("--path waypoints needs --waypoints FILE.csv")
    try:
        poly = paths.load_waypoints_csv(waypoints)
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--waypoints") from None
    return poly, scenarios.waypoint_start(poly)


def load_instance(instance_dir: Path | None, cost: str | None):
    """The drop of --instance (None: the packaged drop), as click parameter errors."""
    if instance_dir is None:
        return None
    import quadmpc

    if cost is not None:
        raise click.BadParameter("--cost chooses a cost of the packaged drop; a drop from "
                                 "--instance has its own", param_hint="--cost")
    try:
        return quadmpc.load(instance_dir)
    except (ValueError, RuntimeError) as exc:
        raise click.BadParameter(str(exc), param_hint="--instance") from None


@click.command()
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
@click.option("--rate-lag", type=float, default=None,
              help="model mismatch: body-rate lag time constant, s  [default: the airframe's]")
@click.option("--drag", type=float, default=None,
              help="model mismatch: linear drag, 1/s  [default: the airframe's]")
@click.option("--airframe", type=click.Choice(AIRFRAME_NAMES), default="report",
              show_default=True, help="vehicle limits and plant lag/drag (docs/flight.md); "
              "--vehicle replaces its limits")
@click.option("--yaw-mode", type=click.Choice(["hold", "path"]), default="hold",
              show_default=True, help="hold the first yaw, or face along the path")
@click.option("--noise/--no-noise", default=True, show_default=True,
              help="state-estimate noise (0.01 m, 0.02 m/s, 0.05 m/s^2 std)")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True)
@click.option("--precision", type=click.Choice(["float32", "float64"]), default="float32",
              show_default=True, help="solver instance (float32 is what flies)")
@click.option("--cost", type=click.Choice(["smooth", "report"]), default=None,
              help="packaged drop's cost: report (the report's cost exactly) or smooth (plus a "
              "small jerk weight, no acceleration chatter at velocity bounds)  [default: smooth]")
@click.option("--instance", "instance_dir", type=click.Path(exists=True, file_okay=False,
              path_type=Path), help="fly a drop written by `quadmpc codegen --out DIR` "
              "(its horizon, weights and control period) instead of the packaged one")
@click.option("--vehicle", "vehicle_file", type=click.Path(exists=True, dir_okay=False,
              path_type=Path), help="vehicle JSON (quadmpc.Vehicle fields)")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=Path("out"),
              show_default=True)
def sim(kind, waypoints, radius, lookahead, duration, wind, wind_mean, thrust_scale, rate_lag,
        drag, airframe, yaw_mode, noise, seed, precision, cost, instance_dir, vehicle_file, out):
    """Fly one path with the C flight step; write trajectory.csv, summary.json and plots."""
    from tqdm import tqdm

    from quadmpc import Controller, Vehicle

    from firmware_sim import scenarios
    from firmware_sim.closed_loop import fly
    from firmware_sim.quadrotor import Quadrotor, Wind

    from .flight_files import save_flight

    if not (np.isfinite(radius) and radius > 0):
        raise click.BadParameter(f"--radius must be > 0, got {radius}")
    if not (np.isfinite(wind) and wind >= 0):
        raise click.BadParameter(f"--wind (gust std) must be finite and >= 0, got {wind}")
    vehicle, mismatch = scenarios.airframe(airframe)
    try:
        vehicle = Vehicle.from_json(vehicle_file) if vehicle_file else vehicle
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--vehicle") from None
    if rate_lag is not None:
        mismatch["rate_lag_tau"] = rate_lag
    if drag is not None:
        mismatch["drag_coeff"] = drag
    path, start = flight_path(kind, radius, waypoints)
    instance = load_instance(instance_dir, cost)
    try:
        ctrl = Controller(vehicle, path, L=lookahead, precision=precision, cost=cost,
                          instance=instance, initial_position=start, yaw_mode=yaw_mode)
    except ValueError as exc:
        raise click.BadParameter(str(exc)) from None
    cost = ctrl.cost
    if not (np.isfinite(duration) and duration >= ctrl.dt):
        raise click.BadParameter(f"--duration must be finite and at least one control step "
                                 f"({ctrl.dt:g} s), got {duration}")
    try:
        gusts = Wind(mean=wind_mean, gust_std=wind, seed=seed) if wind > 0 or any(wind_mean) \
            else None
        params = scenarios.plant_params(vehicle, thrust_scale=thrust_scale, **mismatch)
        quad = Quadrotor(params, p0=start, wind=gusts,
                         noise=scenarios.estimate_noise(seed) if noise else None)
    except ValueError as exc:
        raise click.BadParameter(str(exc)) from None
    steps = int(round(duration / ctrl.dt))
    with tqdm(total=steps, desc=f"sim {kind}", unit="step", leave=False) as bar:
        flight = fly(ctrl, quad, duration, progress=bar)
    save_flight(flight, out, path, vehicle, f"{kind}, L = {lookahead:g} m, {ctrl.instance.name} "
                f"({cost} cost), dt = {ctrl.dt:g} s", path=kind, lookahead_m=lookahead,
                precision=precision, cost=cost, instance=ctrl.instance.name,
                horizon=ctrl.instance.horizon, seed=seed, airframe=airframe,
                yaw_mode=yaw_mode, plant=dict(mismatch, thrust_scale=thrust_scale),
                controller_config=ctrl.config)
    s = flight.summary
    capture = "never" if s["capture_time_s"] is None else f"{s['capture_time_s']:.2f} s"
    click.echo(f"{kind}: cross-track rms {s['cross_track_rms_m']:.3f} m, max "
               f"{s['cross_track_max_m']:.3f} m after capture at {capture}; "
               f"statuses {s['solver_status_counts']}; real-time factor "
               f"{s['real_time_factor']:.0f}x")
    raised = {k: v for k, v in s["health_counts"].items() if v}
    click.echo(f"health flags: {raised if raised else 'none raised'}; final altitude "
               f"{flight.rows[-1, 3]:.3f} m")
    click.echo(f"wrote {out / 'trajectory.csv'}, {out / 'summary.json'}, {out / 'flight.png'}")
