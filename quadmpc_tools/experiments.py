"""`quadmpc experiments`: the report's experiments (its Figs. 3-7), reproduced: line, sinusoid and circle of radius
50, each started off the path, flown with the report's cost and with the smooth (jerk-
weighted, minimum-jerk-flavoured) cost; plus a moving target. `quadmpc experiments --out DIR`.
"""
from __future__ import annotations

from pathlib import Path

import click
import numpy as np

from firmware_sim import scenarios
from firmware_sim.closed_loop import COLUMNS, fly_path

from . import validate as val
from .flight_files import save_flight
from .outputs import OutDir, RunOutput, write_json
from .plots import pyplot
from quadmpc.arguments import read_text

PATH_KINDS = ("line", "sine", "circle")   # the report's order (Figs. 3-7)
COSTS = ("report", "smooth")
SUMMARY_KEYS = ("capture_time_s", "cross_track_rms_m", "cross_track_max_m", "path_completed",
                "thrust_limit_violations", "rate_limit_violations")


# The moving target is flown with its velocity and acceleration as feed-forward (lag ~2 cm;
# position only it would lag ~1.1 m). Capture for this run is "within 1 m".
MOVING_TARGET_CAPTURE_M = 1.0


def run(out: Path, duration: float = 60.0, seed: int = 0, progress=None,
        instance=None) -> dict:
    """Both packaged costs on every report path (compared side by side), and the moving
    target; with ``instance``, that drop's one cost instead of the two."""
    vehicle = scenarios.report_vehicle()
    results: dict[str, dict] = {}
    flights = {}
    costs = COSTS if instance is None else (instance.name,)
    for kind in PATH_KINDS:
        path, start = scenarios.report_path(kind)
        for cost in costs:
            flight = fly_path(path, vehicle, start, duration=duration,
                              cost=None if instance else cost, instance=instance,
                              noise=scenarios.estimate_noise(seed))
            name = f"{kind}_{cost}"
            results[name] = save_flight(flight, out / name, path, vehicle,
                                        f"{kind}, {cost} cost", path=kind, cost=cost, seed=seed)
            flights[name] = flight
            if progress:
                progress.update(1)
        if instance is None:
            compare_costs(flights[f"{kind}_report"], flights[f"{kind}_smooth"], path, vehicle,
                          out / f"compare_{kind}.png", kind)
    flight = fly_path(None, vehicle, (0.0, 0.0, 2.0), duration=min(duration, 30.0),
                      target_fn=scenarios.moving_target_state, capture_m=MOVING_TARGET_CAPTURE_M,
                      instance=instance, noise=scenarios.estimate_noise(seed))
    results["moving_target"] = save_flight(flight, out / "moving_target", None, vehicle,
                                           "moving target (2 m/s circle, climbing)",
                                           path="moving_target",
                                           cost=instance.name if instance else "smooth",
                                           seed=seed)
    if progress:
        progress.update(1)
    write_json(out / "experiments.json", results)
    (out / "experiments.md").write_text(table(results))
    return results


def table(results: dict) -> str:
    lines = ["| run | capture s | cross-track rms / max m | completed | solved / infeasible / "
             "max-iter / invalid input | thrust, rate violations | a mismatch max m/s² | "
             "rates rms rad/s |",
             "|---|---|---|---|---|---|---|---|"]
    for name, s in results.items():
        c = s["solver_status_counts"]
        mm = s.get("model_mismatch", {})
        note = " (partial)" if s.get("partial") else ""
        if s.get("invalid_steps"):
            note += f" ({s['invalid_steps']} steps INVALID_INPUT)"
        lines.append(
            f"| {name}{note} | {_num(s['capture_time_s'])} | {_num(s['cross_track_rms_m'])} / "
            f"{_num(s['cross_track_max_m'])} | {s['path_completed']} | {c['SOLVED']} / "
            f"{c['INFEASIBLE']} / {c['MAX_ITER']} / {c['INVALID_INPUT']} | {s['thrust_limit_violations']}, {s['rate_limit_violations']} | "
            f"{_num(mm.get('acceleration_mps2_max'), 'n/a')} | "
            f"{_num(s['body_rate_rms'], 'n/a')} |")
    return "\n".join(lines) + "\n"


def _num(value, none: str = "never") -> str:
    return none if value is None else f"{value:.2f}"


def compare_costs(report, smooth, path, vehicle, png: Path, kind: str) -> None:
    """The report's comparison with the minimum-jerk-style cost, side by side."""
    plt = pyplot()
    if plt is None:
        return
    idx = {n: i for i, n in enumerate(COLUMNS)}
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
    ref = path.sample(600)
    ax[0].plot(ref[:, 0], ref[:, 1], "k--", lw=1, label="path")
    for flight, label in ((report, "report cost"), (smooth, "smooth cost")):
        r = flight.rows
        ax[0].plot(r[:, idx["x"]], r[:, idx["y"]], lw=1.2, label=label)
        ax[1].plot(r[:, 0], r[:, idx["jx"]], lw=0.8, label=label)
        ax[2].plot(r[:, 0], np.hypot(r[:, idx["wx"]], r[:, idx["wy"]]), lw=0.8, label=label)
    ax[0].set_aspect("equal", adjustable="datalim")
    ax[0].set_title(f"{kind}: XY")
    ax[1].set_title("x-axis jerk applied [m/s³]")
    ax[2].set_title("‖(ω1, ω2)‖ commanded [rad/s]")
    ax[2].axhline(vehicle.omega_max, color="r", ls=":", lw=1)
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    ax[1].set_xlabel("t [s]"), ax[2].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(png, dpi=100)
    plt.close(fig)


@click.command()
@click.option("--out", type=OutDir(),
              default=Path("out/experiments"), show_default=True,
              help="output directory (written whole or not at all)")
@click.option("--duration", type=val.Real(1.0, val.MAX_DURATION_S, unit="s"), default=60.0,
              show_default=True, help="s per flight")
@click.option("--seed", type=val.SEED, default=0, show_default=True)
@click.option("--instance", "instance_dir", type=click.Path(exists=True, file_okay=False,
              path_type=Path), help="fly a drop written by `quadmpc codegen --out DIR` "
              "instead of the packaged drop's two costs")
def experiments(out, duration, seed, instance_dir):
    """The report's experiments: line, sine, circle r=50 with both costs, and a moving target.

    Exit status 0; 2 for a bad option (nothing written); 1 when a flight could not complete
    or had refused steps (everything is written, the run is marked in experiments.md/json)."""
    from tqdm import tqdm

    from .sim_cmd import load_instance

    instance = load_instance(instance_dir, None)
    costs = COSTS if instance is None else (instance.name,)
    runs = len(PATH_KINDS) * len(costs) + 1
    names = [f"{k}_{c}" for k in PATH_KINDS for c in costs] + ["moving_target"]
    expected = tuple(f"{n}/{f}" for n in names
                     for f in ("trajectory.csv", "summary.json", "flight.png")) + \
        tuple(f"compare_{k}.png" for k in PATH_KINDS) + ("experiments.json", "experiments.md")
    with RunOutput(out, expected=expected) as staged:
        with tqdm(total=runs, desc="experiments", leave=False) as bar:
            results = run(staged.staging, duration=duration, seed=seed, progress=bar,
                          instance=instance)
        staged.commit()
    click.echo(read_text(out / "experiments.md"))
    click.echo(f"wrote {out}/ (per-run trajectory.csv, summary.json, flight.png; compare_*.png)")
    bad = {name: s for name, s in results.items() if s.get("partial") or s.get("invalid_steps")}
    if bad:
        raise val.RunIncomplete("not every flight completed: " + "; ".join(
            f"{name}: {s['end_reason'] or str(s['invalid_steps']) + ' steps INVALID_INPUT'}"
            for name, s in bad.items()))
