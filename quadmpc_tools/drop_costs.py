"""What a generated drop costs, per (horizon, step): the table of docs/codegen.md.

    python -m quadmpc_tools.drop_costs --out build/drop-costs [--sweep 3:0.1 5:0.08 ...]
        [--limit 120] [--problems 3000]

For each (N, dt) it generates a drop with the packaged drop's two costs under the packaged
name "qmpc" (so the firmware harnesses of firmware/ build it unchanged), then measures:

* conditioning of the d -> jerk map (model.json) and the stack estimate of the generator;
* host: active-set changes per float32/float64 axis solve on seeded random problems
  (quadmpc_tools/reference.py's families), median and max;
* Cortex-M4F (arm-none-eabi-gcc -O2, firmware/Makefile): flash and static stack of the float32
  axis solve and flight step (fwtool size / stack), and instructions per call under QEMU on the
  first --limit records of the packaged SIL inputs (fwtool icount);
* closed loop (smooth cost, float32): 20 s hover after a +0.5 m step and the report's circle
  with the CLI noise.

Instruction counts are of the SIL inputs recorded with the packaged controller (states at
0.08 s spacing), replayed by each drop's own solver: they compare solver cost across N, not
a flight at that N. Needs the ARM toolchain and QEMU; --no-firmware skips those columns.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
from quadmpc.arguments import read_text

ROOT = Path(__file__).resolve().parent.parent
FIRMWARE = ROOT / "firmware"
DEFAULT_SWEEP = ((3, 0.1), (5, 0.08), (10, 0.04), (20, 0.02), (40, 0.01))
QEMU_FLAGS = ["-M", "mps2-an386", "-nographic", "-monitor", "none", "-serial", "none"]


def run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, check=True, capture_output=True, text=True, **kw)


def generate(out: Path, horizon: int, dt: float) -> dict:
    from quadmpc_codegen import emit
    from quadmpc_codegen.spec import PACKAGED, DropSpec

    spec = DropSpec(name="qmpc", horizon=horizon, dt=dt, costs=PACKAGED.costs)
    return emit.generate(out, spec)


def host_iterations(drop: Path, problems: int) -> dict:
    """Active-set changes per solve on seeded random problems, per instance."""
    import quadmpc
    from quadmpc import AxisLimits, AxisMPC

    from . import reference as ref

    rng = np.random.default_rng(2026)
    probs = ref.random_problems(rng, problems)
    out = {}
    for cost in ("report", "smooth"):
        inst = quadmpc.load(drop, cost)
        for precision in ("float32", "float64"):
            mpc = AxisMPC(precision, instance=inst)
            its = np.array([mpc.solve(p.p0, p.v0, p.a0, p.target,
                                      AxisLimits(*p.limits)).iterations for p in probs])
            out[f"{cost}_{precision}"] = {"median": float(np.median(its)),
                                          "max": int(its.max())}
    return out


def closed_loop(drop: Path) -> dict:
    import quadmpc
    from quadmpc import Controller

    from firmware_sim import scenarios as sc
    from firmware_sim.closed_loop import COLUMNS, fly, fly_path
    from firmware_sim.quadrotor import Quadrotor

    inst = quadmpc.load(drop, "smooth")
    vehicle = sc.report_vehicle()
    hover = fly(Controller(vehicle, None, instance=inst),
                Quadrotor(sc.plant_params(vehicle), p0=(0.0, 0.0, 1.5)), 20.0,
                target_fn=lambda t: np.array([0.0, 0.0, 2.0]))
    t = hover.rows[:, 0]
    z = hover.rows[t >= 10.0, COLUMNS.index("z")]
    path, start = sc.report_path("circle")
    circle = fly_path(path, vehicle, start, duration=40.0, instance=inst,
                      noise=sc.estimate_noise(0))
    s = circle.summary
    r = circle.rows
    m = r[:, 0] >= s["capture_time_s"]
    rates = np.sqrt(np.mean(r[m, COLUMNS.index("wx")] ** 2 + r[m, COLUMNS.index("wy")] ** 2))
    return {"hover_z_pp_m": float(np.ptp(z)), "circle_ct_rms_m": s["cross_track_rms_m"],
            "circle_rates_rms": float(rates),
            "circle_infeasible": s["solver_status_counts"]["INFEASIBLE"]}


def warm_resized(line: str, horizon: int) -> str:
    """A flight record of the packaged drop (N = 5) for a drop of another horizon: the memory's
    three warm starts hold N + 3 ids there, so they are replaced by empty ones of this N (the
    record's first step solves cold; chained records carry the replay's own warm starts)."""
    from quadmpc_tools.firmware import sil_words as sw

    words = line.split()
    at = 1 + sw.MEMORY_AT + sw.MEMORY_REALS      # after "flight" and the memory's reals
    empty = ["00000000"] * (3 + horizon + 3)
    words[at:at + 3 * sw.WARM_WORDS] = empty * 3
    return " ".join(words)


def firmware(drop: Path, build: Path, inputs: Path, limit: int, horizon: int) -> dict:
    """ARM build through firmware/Makefile, then size, stack and QEMU instruction counts."""
    py = sys.executable
    fwtool = [py, "-m", "quadmpc_tools.firmware.fwtool"]
    run(["make", "-C", str(FIRMWARE), f"GENERATED={drop}", f"BUILD={build}", f"PYTHON={py}",
         "firmware-lib"])
    arm = build / "arm"
    run([*fwtool, "size", str(arm / "qmpc" / "libqmpc.a"), "--footprint",
         str(arm / "footprint.elf"), "--baseline", str(arm / "footprint_baseline.elf"),
         "--linked", "qmpc_smooth_f32_flight_step", str(arm / "footprint_flight.elf"),
         str(arm / "footprint_flight_baseline.elf"), "--json", str(build / "size.json")])
    run([*fwtool, "stack", "--entry", "qmpc_smooth_f32_axis_solve", "--also",
         "qmpc_smooth_f32_flight_step", "--elf", str(arm / "whole_lib.elf"),
         *map(str, sorted((arm / "qmpc").glob("*.ci"))), "--json", str(build / "stack.json")])
    counts = {}
    for kind, name, entry in (("axis", "inputs.txt", "qmpc_report_f32_axis_solve"),
                              ("flight", "flight_inputs.txt", "qmpc_smooth_f32_flight_step")):
        work = build / f"icount-{kind}"
        work.mkdir(parents=True, exist_ok=True)
        lines = [line for line in read_text(inputs / name).splitlines()
                 if line and not line.startswith("#")][:limit]
        if kind == "flight":
            lines = [warm_resized(line, horizon) for line in lines]
        (work / name).write_text("\n".join(lines) + "\n")
        run(["qemu-system-arm", *QEMU_FLAGS, "-semihosting-config",
             f"enable=on,target=native,arg=replay.elf,arg={name},arg=out.txt,arg=report.txt",
             "-kernel", str(arm / "replay.elf")], cwd=work, timeout=1200)
        run([*fwtool, "icount", "--elf", str(arm / "replay.elf"), "--cwd", str(work),
             "--inputs", name, "--report", str(work / "report.txt"), "--entry", entry,
             "--timeout", "3000", "--json", str(work / "icount.json")], timeout=3600)
        counts[kind] = json.loads(read_text(work / "icount.json"))["instructions"]
    size = json.loads(read_text(build / "size.json"))
    stack = {e["entry"]: e["bytes"] for e in json.loads(read_text(build / "stack.json"))["entries"]}
    return {"size": size, "stack": stack, "icount": counts}


def row(horizon, dt, meta, iters, loop, fw) -> str:
    inst = meta["instances"]
    cond = f"{inst['qmpc_report_f32']['condition_d_map']:.3g} / " \
           f"{inst['qmpc_smooth_f32']['condition_d_map']:.3g}"
    it = " / ".join(f"{iters[k]['median']:.0f}, {iters[k]['max']}"
                    for k in ("report_float32", "smooth_float32"))
    cells = [f"{horizon}", f"{dt:g} ({1 / dt:g} Hz)", str(meta["options"]["max_iter"]), cond, it]
    if fw:
        linked = fw["size"]["linked"]
        axis = linked.get("qmpc_report_f32_axis_solve", {})
        flight = linked.get("qmpc_smooth_f32_flight_step", {})
        cells += [f"{axis.get('flash', '?')} / {flight.get('flash', '?')}",
                  f"{fw['stack'].get('qmpc_smooth_f32_axis_solve', '?')} / "
                  f"{fw['stack'].get('qmpc_smooth_f32_flight_step', '?')}",
                  f"{fw['icount']['axis']['median']:,.0f} / {fw['icount']['axis']['max']:,.0f}",
                  f"{fw['icount']['flight']['median']:,.0f} / "
                  f"{fw['icount']['flight']['max']:,.0f}"]
    cells += [f"{loop['hover_z_pp_m']:.1e}",
              f"{loop['circle_ct_rms_m']:.3f} / {loop['circle_rates_rms']:.3f}"]
    return "| " + " | ".join(cells) + " |"


#: the generator's per-instance algorithm choices (codegen/ctext.py solver_choices), as model.json
#: records them, and why each is taken
CHOICES_HEAD = ["N", "dt", "cost", "warm fast path (N <= 10)", "Gram table (4 N <= 48)",
                "structured scan (N >= 10 and amplification <= 4 N)", "scan amplification",
                "phase-B test skipped when rounding-safe: f32 / f64", "unroll"]


def choices_rows(horizon: int, dt: float, meta: dict) -> list[str]:
    """One row per cost: the choices of its float32 instance (and float64's rounding test)."""
    yes = {True: "yes", False: "no"}
    rows = []
    for cost in ("report", "smooth"):
        f32 = meta["instances"][f"qmpc_{cost}_f32"]["solver"]
        f64 = meta["instances"][f"qmpc_{cost}_f64"]["solver"]
        rows.append(f"| {horizon} | {dt:g} | {cost} | {yes[f32['warm_fast_path']]} | "
                    f"{yes[f32['gram_table']]} | {yes[f32['structured_scan']]} | "
                    f"{f32['scan_amplification']:.0f} | {yes[f32['rounding_safe']]} / "
                    f"{yes[f64['rounding_safe']]} | {f32['unroll']} |")
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m quadmpc_tools.drop_costs",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "build" / "drop-costs")
    ap.add_argument("--sweep", nargs="+", default=[f"{n}:{dt:g}" for n, dt in DEFAULT_SWEEP],
                    help="N:dt pairs")
    ap.add_argument("--limit", type=int, default=120, help="SIL records per icount")
    ap.add_argument("--problems", type=int, default=3000, help="random problems per instance")
    ap.add_argument("--no-firmware", action="store_true")
    ap.add_argument("--choices-only", action="store_true",
                    help="generate the drops and print only the solver-choice table (seconds)")
    args = ap.parse_args(argv)
    sweep = []
    for item in args.sweep:
        n, _, dt = item.partition(":")
        sweep.append((int(n), float(dt)))
    args.out = args.out.resolve()          # make -C firmware runs elsewhere
    args.out.mkdir(parents=True, exist_ok=True)
    inputs = args.out / "inputs"
    choice_lines = ["| " + " | ".join(CHOICES_HEAD) + " |", "|" + "---|" * len(CHOICES_HEAD)]
    if args.choices_only:
        for horizon, dt in sweep:
            meta = generate(args.out / f"N{horizon}-dt{dt:g}" / "drop", horizon, dt)
            choice_lines += choices_rows(horizon, dt, meta)
        print("\n".join(choice_lines))
        return 0
    if not args.no_firmware:
        # recorded afresh every run: a kept file may be of an older SIL format (the replay
        # refuses it), and recording takes seconds against the traces' minutes
        inputs.mkdir(exist_ok=True)
        rec = [sys.executable, "-m", "quadmpc_tools.firmware.sil_record"]
        run([*rec, "-o", str(inputs / "inputs.txt")])
        run([*rec, "--flight", "-o", str(inputs / "flight_inputs.txt")])
    head = ["N", "dt (rate)", "max_iter", "cond(R) f32 report / smooth",
            "changes per solve f32 report / smooth (median, max)"]
    if not args.no_firmware:
        head += ["M4F flash B: axis / flight", "M4F stack B: axis / flight",
                 "M4F instructions axis (median / max)", "M4F instructions flight step"]
    head += ["hover z p-p m", "noisy circle ct rms m / rates rad/s"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    results = {}
    for horizon, dt in sweep:
        work = args.out / f"N{horizon}-dt{dt:g}"
        print(f"N = {horizon}, dt = {dt:g}: generating", file=sys.stderr, flush=True)
        meta = generate(work / "drop", horizon, dt)
        iters = host_iterations(work / "drop", args.problems)
        loop = closed_loop(work / "drop")
        fw = None if args.no_firmware else firmware(work / "drop", work / "fw", inputs,
                                                    args.limit, horizon)
        results[f"{horizon}:{dt:g}"] = {"iterations": iters, "closed_loop": loop, "firmware": fw,
                                        "max_iter": meta["options"]["max_iter"]}
        lines.append(row(horizon, dt, meta, iters, loop, fw))
        choice_lines += choices_rows(horizon, dt, meta)
        print(lines[-1], flush=True)
    lines += ["", "Solver choices of the generator (codegen/ctext.py solver_choices):", ""] \
        + choice_lines
    (args.out / "drop_costs.json").write_text(json.dumps(results, indent=2) + "\n")
    (args.out / "drop_costs.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"wrote {args.out / 'drop_costs.md'} and drop_costs.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
