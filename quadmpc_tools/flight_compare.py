"""Overlay the trajectories of two `quadmpc sim` runs (e.g. two versions of a change):

    python -m quadmpc_tools.flight_compare RUN_A/trajectory.csv RUN_B/trajectory.csv \\
        --labels a b --title "circle, no noise" --out compare.png

Panels: altitude, thrust, roll/pitch body-rate norm, cross-track, and yaw when both runs
logged it. Columns are read by name (firmware_sim.closed_loop.COLUMNS), so runs of older
versions with fewer columns overlay too.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from .plots import pyplot

PANELS = (("z", "altitude z [m]"), ("thrust", "thrust [m/s²]"),
          ("rates", "‖(ω1, ω2)‖ [rad/s]"), ("cross_track", "cross-track [m]"),
          ("yaw", "yaw [deg]"))


def read(path: Path) -> dict:
    data = np.genfromtxt(path, delimiter=",", names=True)
    out = {name: np.asarray(data[name], float) for name in data.dtype.names}
    out["rates"] = np.hypot(out["wx"], out["wy"])
    if "yaw" in out:
        out["yaw"] = np.degrees(out["yaw"])
    return out


def compare(runs: list[dict], labels: list[str], title: str, out: Path) -> Path | None:
    plt = pyplot()
    if plt is None:
        return None
    panels = [p for p in PANELS if all(p[0] in r for r in runs)]
    fig, ax = plt.subplots(len(panels), 1, figsize=(10, 2.4 * len(panels)), sharex=True)
    for a, (name, label) in zip(np.atleast_1d(ax), panels):
        for run, lab in zip(runs, labels):
            a.plot(run["t"], run[name], lw=1.1, label=lab)
        a.set_ylabel(label)
        a.grid(alpha=0.3)
    np.atleast_1d(ax)[0].legend(fontsize=8)
    np.atleast_1d(ax)[-1].set_xlabel("t [s]")
    fig.suptitle(title)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m quadmpc_tools.flight_compare",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("csv", nargs="+", type=Path, help="trajectory.csv of each run")
    ap.add_argument("--labels", nargs="+", help="one per run (default: the directory names)")
    ap.add_argument("--title", default="")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    labels = args.labels or [p.parent.name for p in args.csv]
    if len(labels) != len(args.csv):
        ap.error(f"--labels: {len(labels)} labels for {len(args.csv)} runs")
    missing = [str(p) for p in args.csv if not p.is_file()]
    if missing:
        ap.error(f"no such trajectory file: {', '.join(missing)}")
    written = compare([read(p) for p in args.csv], labels, args.title, args.out)
    print(f"wrote {written}" if written else "matplotlib missing: nothing written")
    return 0


if __name__ == "__main__":
    sys.exit(main())
