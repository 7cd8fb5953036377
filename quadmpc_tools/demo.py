"""`python -m quadmpc_tools.demo --out DIR`: one axis of the MPC in closed loop on the exact triple
integrator (a 10 m step from rest), float64 and float32 instances side by side, plotted
against the limits. A quick look at the solver before the full quadrotor simulation."""
from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from quadmpc.axis import AxisMPC
from quadmpc.limits import AxisLimits


def closed_loop(mpc: AxisMPC, limits: AxisLimits, target: float, duration: float):
    dt = mpc.dt
    steps = int(round(duration / dt))
    x = np.zeros(3)
    log = {"t": [], "p": [], "v": [], "a": [], "j": [], "us": [], "status": []}
    for k in range(steps):
        t0 = time.perf_counter()
        sol = mpc.solve(x[0], x[1], x[2], target, limits)
        log["us"].append((time.perf_counter() - t0) * 1e6)
        j = sol.jerk[0]
        # the plant: the solver's own exact prediction of step 1 under jerk[0] (the generated
        # ZOH map, so the demo holds no second copy of the model)
        x = np.array([sol.position[0], sol.velocity[0], sol.acceleration[0]])
        for key, val in zip(("t", "p", "v", "a", "j", "status"),
                            ((k + 1) * dt, x[0], x[1], x[2], j, int(sol.status))):
            log[key].append(val)
    return {k: np.asarray(v) for k, v in log.items()}


def _real(low: float, high: float, low_open: bool = True):
    """argparse type: a finite number in (low, high] (strict decimal syntax)."""
    from quadmpc.paths import parse_number

    def convert(text: str) -> float:
        x = parse_number(text)          # ValueError -> argparse's usage error (status 2)
        if not (math.isfinite(x) and (x > low if low_open else x >= low) and x <= high):
            raise argparse.ArgumentTypeError(f"must be finite and in "
                                             f"{'(' if low_open else '['}{low:g}, {high:g}], "
                                             f"got {text!r}")
        return x
    convert.__name__ = "number"
    return convert


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m quadmpc_tools.demo", description=__doc__)
    ap.add_argument("--out", type=Path, default=Path("out"))
    ap.add_argument("--target", type=_real(-1e4, 1e4), default=10.0, help="step size in m")
    ap.add_argument("--duration", type=_real(0.0, 600.0), default=6.0, help="s (at most 600)")
    ap.add_argument("--v-max", type=_real(0.0, 1e3), default=3.0)
    ap.add_argument("--a-max", type=_real(0.0, 1e3), default=5.0)
    ap.add_argument("--j-max", type=_real(0.0, 1e4), default=60.0)
    args = ap.parse_args(argv)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    limits = AxisLimits(-np.inf, np.inf, args.v_max, -args.a_max, args.a_max, args.j_max)
    runs = {prec: closed_loop(AxisMPC(prec), limits, args.target, args.duration)
            for prec in ("float64", "float32")}
    if int(round(args.duration / AxisMPC("float64").dt)) < 1:
        ap.error(f"--duration must be at least one control step, got {args.duration:g}")
    try:
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        ap.error(f"--out {args.out}: cannot create the directory: {exc.strerror or exc}")
    fig, axes = plt.subplots(4, 1, sharex=True, figsize=(8, 9))
    bounds = [None, limits.v_max, (limits.a_min, limits.a_max), limits.j_max]
    for ax, key, label, bound in zip(axes, "pvaj", ("p [m]", "v [m/s]", "a [m/s²]", "j [m/s³]"),
                                     bounds):
        for prec, log in runs.items():
            ax.plot(log["t"], log[key], label=prec, ls="-" if prec == "float64" else "--")
        if isinstance(bound, tuple):
            for b in bound:
                ax.axhline(b, color="k", lw=0.8, ls=":")
        elif bound is not None:
            ax.axhline(bound, color="k", lw=0.8, ls=":")
            ax.axhline(-bound, color="k", lw=0.8, ls=":")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].axhline(args.target, color="r", lw=0.8, label="target")
    axes[0].legend()
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"One axis of the jerk MPC, closed loop: {args.target:g} m step, "
                 f"|v|≤{limits.v_max:g}, |a|≤{args.a_max:g}, |j|≤{limits.j_max:g}")
    fig.tight_layout()
    png = args.out / "demo_axis.png"
    fig.savefig(png, dpi=110)
    for prec, log in runs.items():
        print(f"{prec}: final p = {log['p'][-1]:.4f} m, max |v| = {np.abs(log['v']).max():.3f} "
              f"(v_max {limits.v_max}), statuses {np.bincount(log['status'], minlength=4)}, "
              f"median solve via Python {np.median(log['us']):.1f} us")
    print(f"wrote {png}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
