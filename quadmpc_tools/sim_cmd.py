"""`quadmpc sim`: fly one path in the simulator and write trajectory.csv, summary.json and
flight.png."""
from __future__ import annotations

from pathlib import Path

import click

from . import validate as val
from .outputs import OutDir

PATHS = ("line", "circle", "sine", "waypoints")
AIRFRAME_NAMES = ("report", "agile", "crazyflie", "slow")   # firmware_sim.scenarios.AIRFRAMES
OUTPUT_FILES = ("trajectory.csv", "summary.json", "flight.png")
#: which option a refused plant argument comes from (ArgumentError.argument -> option); a
#: start the plant cannot hold (a0 beyond its thrust) comes from the thrust scale
PLANT_OPTIONS = {"thrust_scale": "--thrust-scale", "a0": "--thrust-scale",
                 "rate_lag_tau": "--rate-lag", "drag_coeff": "--drag", "mean": "--wind-mean",
                 "gust_std": "--wind", "seed": "--seed"}

VEHICLE_HELP = """\b
Vehicle JSON (--vehicle FILE): one object of quadmpc.Vehicle fields, numbers in SI units.
Required: f_min, f_max (mass-normalised thrust, m/s^2; 0 < f_min < g < f_max), omega_max
(roll/pitch rate limit, rad/s), v_max_xy, v_max_z (m/s). Optional: g (default 9.81),
horizontal_share (0..1, default 0.5), p_min, p_max ([x, y, z] in m, null = unbounded),
name and description (strings). Strict JSON: no NaN/Infinity, no duplicate or unknown keys.
Samples ship with the package: quadmpc_tools/data/vehicle_agile.json and
vehicle_crazyflie.json (the agile and crazyflie airframes of --airframe).
\b
Exit status: 0 done; 2 bad option or file (nothing flown, nothing written); 1 the flight
could not complete (it left the guidance range, the plant diverged, or steps were refused
as INVALID_INPUT): the files are written, summary.json says "partial" and why."""


def flight_path(kind: str, radius: float, waypoints: Path | None):
    """(path, start) for the CLI's --path, as click parameter errors."""
    from firmware_sim import scenarios

    if kind != "waypoints":
        if waypoints is not None:
            raise click.BadParameter("--waypoints needs --path waypoints",
                                     param_hint="'--waypoints'")
        try:
            return scenarios.report_path(kind, radius)
        except ValueError as exc:      # e.g. a radius outside what the C guidance accepts
            raise val.bad("--radius", exc) from None
    if waypoints is None:
        raise click.BadParameter("--path waypoints needs --waypoints FILE.csv",
                                 param_hint="'--waypoints'")
    poly = val.waypoints_file(waypoints)
    return poly, scenarios.waypoint_start(poly)


def load_instance(instance_dir: Path | None, cost: str | None):
    """The drop of --instance (None: the packaged drop), as click parameter errors."""
    return val.instance_dir(instance_dir, cost)


@click.command(epilog=VEHICLE_HELP)
@click.option("--path", "kind", type=click.Choice(PATHS), default="circle", show_default=True)
@click.option("--waypoints", type=click.Path(exists=True, dir_okay=False, path_type=Path),
              help="CSV with header x,y,z (one waypoint per row, m) for --path waypoints")
@click.option("--radius", type=val.positive("m"), default=50.0, show_default=True,
              help="circle radius, m (float32: up to 1e4 less the lookahead, float64: up to 1e6 "
              "less it)")
@click.option("--lookahead", type=val.positive("m"), default=5.0, show_default=True,
              help="NLGL L, m")
@click.option("--duration", type=val.positive("s", max=val.MAX_DURATION_S), default=60.0,
              show_default=True, help=f"s (at most {val.MAX_DURATION_S:g})")
@click.option("--wind", type=val.nonnegative("m/s", max=val.MAX_WIND_MPS), default=0.0,
              show_default=True, help="gust std, m/s")
@click.option("--wind-mean", type=(val.Real(-val.MAX_WIND_MPS, val.MAX_WIND_MPS, unit="m/s"),) * 3,
              default=(0.0, 0.0, 0.0), show_default=True,
              help="mean wind velocity, m/s (x y z)")
@click.option("--thrust-scale", type=val.Real(), default=1.0, show_default=True,
              help="model mismatch: achieved thrust / commanded, in [%g, %g]"
              % val.THRUST_SCALE_RANGE)
@click.option("--rate-lag", type=val.nonnegative("s", max=val.MAX_RATE_LAG_S), default=None,
              help="model mismatch: body-rate lag time constant, s  [default: the airframe's]")
@click.option("--drag", type=val.nonnegative("1/s", max=val.MAX_DRAG), default=None,
              help="model mismatch: linear drag, 1/s  [default: the airframe's]")
@click.option("--airframe", type=click.Choice(AIRFRAME_NAMES), default="report",
              show_default=True, help="vehicle limits and plant lag/drag (docs/flight.md); "
              "--vehicle replaces its limits")
@click.option("--yaw-mode", type=click.Choice(["hold", "path"]), default="hold",
              show_default=True, help="hold the first yaw, or face along the path")
@click.option("--noise/--no-noise", default=True, show_default=True,
              help="state-estimate noise (0.01 m, 0.02 m/s, 0.05 m/s^2 std)")
@click.option("--seed", type=val.SEED, default=0, show_default=True)
@click.option("--precision", type=click.Choice(["float32", "float64"]), default="float32",
              show_default=True, help="solver instance (float32 is what flies)")
@click.option("--cost", type=click.Choice(["smooth", "report"]), default=None,
              help="packaged drop's cost: report (the report's cost exactly) or smooth (plus a "
              "small jerk weight, no acceleration chatter at velocity bounds); with --instance, "
              "one of that drop's costs (a --packaged copy holds both)  [default: smooth]")
@click.option("--instance", "instance_dir", type=click.Path(exists=True, file_okay=False,
              path_type=Path), help="fly a drop written by `quadmpc codegen --out DIR` "
              "(its horizon, weights and control period) instead of the packaged one")
@click.option("--vehicle", "vehicle_file", type=click.Path(exists=True, dir_okay=False,
              path_type=Path), help="vehicle JSON (schema below)")
@click.option("--out", type=OutDir(), default=Path("out"),
              show_default=True, help="output directory (written whole or not at all)")
def sim(kind, waypoints, radius, lookahead, duration, wind, wind_mean, thrust_scale, rate_lag,
        drag, airframe, yaw_mode, noise, seed, precision, cost, instance_dir, vehicle_file, out):
    """Fly one path with the C flight step; write trajectory.csv, summary.json and plots."""
    from tqdm import tqdm

    from firmware_sim import scenarios
    from firmware_sim.closed_loop import fly
    from firmware_sim.quadrotor import Quadrotor, Wind
    from quadmpc import ArgumentError

    from .flight_files import save_flight
    from .outputs import RunOutput

    # ---- every input, before anything is flown or written
    vehicle, mismatch = scenarios.airframe(airframe)
    vehicle = val.vehicle_file(vehicle_file) or vehicle
    if rate_lag is not None:
        mismatch["rate_lag_tau"] = rate_lag
    if drag is not None:
        mismatch["drag_coeff"] = drag
    instance = load_instance(instance_dir, cost)
    path, start = flight_path(kind, radius, waypoints)
    path_option = {"circle": "--radius", "waypoints": "--waypoints"}.get(kind, "--path")
    val.path_for(path, precision, path_option, L=lookahead, source=waypoints)
    ctrl = val.controller({"vehicle": "--vehicle" if vehicle_file else "--airframe",
                           "path": path_option, "initial_position": path_option},
                          vehicle=vehicle, path=path, lookahead=lookahead, precision=precision,
                          cost=cost, instance=instance, initial_position=start,
                          yaw_mode=yaw_mode)
    cost = ctrl.cost
    steps = val.duration_steps(duration, ctrl.dt)
    lo, hi = val.THRUST_SCALE_RANGE
    if not lo <= thrust_scale <= hi:
        raise click.BadParameter(f"the plant's thrust_scale must be in [{lo:g}, {hi:g}], got "
                                 f"{thrust_scale:g}", param_hint="'--thrust-scale'")
    try:
        gusts = Wind(mean=wind_mean, gust_std=wind, seed=seed) if wind > 0 or any(wind_mean) \
            else None
        params = scenarios.plant_params(vehicle, thrust_scale=thrust_scale, **mismatch)
        quad = Quadrotor(params, p0=start, wind=gusts,
                         noise=scenarios.estimate_noise(seed) if noise else None)
    except ArgumentError as exc:
        raise val.bad(PLANT_OPTIONS.get(exc.argument, "--wind"), exc) from None

    # ---- fly, then write all files or none
    with RunOutput(out, expected=OUTPUT_FILES) as run:
        with tqdm(total=steps, desc=f"sim {kind}", unit="step", leave=False) as bar:
            flight = fly(ctrl, quad, duration, progress=bar)
        save_flight(flight, run.staging, path, vehicle,
                    f"{kind}, L = {lookahead:g} m, {ctrl.instance.name} ({cost} cost), "
                    f"dt = {ctrl.dt:g} s", path=kind, lookahead_m=lookahead,
                    precision=precision, cost=cost, instance=ctrl.instance.name,
                    horizon=ctrl.instance.horizon, seed=seed, airframe=airframe,
                    yaw_mode=yaw_mode, plant=dict(mismatch, thrust_scale=thrust_scale),
                    controller_config=ctrl.config)
        files = run.commit()
    s = flight.summary
    click.echo(flight_line(kind, s))
    raised = {k: v for k, v in s["health_counts"].items() if v}
    final = f"{flight.rows[-1, 3]:.3f} m" if len(flight.rows) else "none (no step flown)"
    click.echo(f"health flags: {raised if raised else 'none raised'}; final altitude {final}")
    click.echo("wrote " + ", ".join(str(f) for f in files))
    check_complete(s, out)


def _m(x) -> str:
    return "n/a" if x is None else f"{x:.3f}"


def flight_line(kind: str, s: dict) -> str:
    capture = "never" if s["capture_time_s"] is None else f"{s['capture_time_s']:.2f} s"
    rtf = "n/a" if s["real_time_factor"] is None else f"{s['real_time_factor']:.0f}x"
    return (f"{kind}: cross-track rms {_m(s['cross_track_rms_m'])} m, max "
            f"{_m(s['cross_track_max_m'])} m after capture at {capture}; statuses "
            f"{s['solver_status_counts']}; real-time factor {rtf}")


def check_complete(summary: dict, out: Path, what: str = "the flight") -> None:
    """RunIncomplete (exit status 1, one line) if the flight ended early or had refused
    steps; the outputs are already written and say so."""
    if summary.get("partial"):
        raise val.RunIncomplete(f"{what} did not complete: {summary['end_reason']} "
                                f"(partial results in {out})")
    n = summary.get("invalid_steps", 0)
    if n:
        errors = ", ".join(f"{k} x{v}" for k, v in summary.get("invalid_step_errors",
                                                               {}).items())
        raise val.RunIncomplete(f"{what}: {n} of {summary['steps']} control steps were "
                                f"refused as INVALID_INPUT ({errors}); they are not counted "
                                f"as tracking (results in {out})")
