"""Figures of one flight (the report's Figs. 3-7 and the inputs against their limits)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from firmware_sim.closed_loop import COLUMNS

_NOTE_SHOWN = False


def pyplot():
    """matplotlib.pyplot on the Agg backend, or None (with a one-time note) when the optional
    dependency is missing: figures are skipped, data files are still written."""
    global _NOTE_SHOWN
    try:
        import matplotlib
    except ImportError:
        if not _NOTE_SHOWN:
            import sys
            print("note: figures skipped (pip install 'quadmpc[plots]' for matplotlib)",
                  file=sys.stderr)
            _NOTE_SHOWN = True
        return None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_flight(flight, path, vehicle, out: Path, title: str = "") -> list[Path]:
    plt = pyplot()
    if plt is None:
        return []
    col = {name: flight.rows[:, i] for i, name in enumerate(COLUMNS)}
    t = col["t"]
    fig, ax = plt.subplots(3, 3, figsize=(15, 12))
    a = ax[0, 0]
    if path is not None:
        ref = path.sample(600)
        a.plot(ref[:, 0], ref[:, 1], "k--", lw=1, label="path")
    else:
        a.plot(col["vtp_x"], col["vtp_y"], "k--", lw=1, label="moving target")
    a.plot(col["x"], col["y"], lw=1.5, label="flown")
    a.plot(col["vtp_x"][::5], col["vtp_y"][::5], ".", ms=3, label="VTP (every 5th)")
    a.plot(col["x"][0], col["y"][0], "go", label="start")
    a.set_aspect("equal", adjustable="datalim")
    a.set_xlabel("x [m]"), a.set_ylabel("y [m]"), a.set_title("XY path")
    a.legend(fontsize=8)
    a = ax[0, 1]
    a.plot(col["x"], col["vx"], lw=1)
    a.set_xlabel("x [m]"), a.set_ylabel("vx [m/s]"), a.set_title("x axis: position vs velocity")
    a = ax[0, 2]
    a.plot(col["x"], col["ax"], lw=1)
    a.set_xlabel("x [m]"), a.set_ylabel("ax [m/s²]")
    a.set_title("x axis: position vs acceleration")
    a = ax[1, 0]
    a.plot(t, col["thrust"], lw=1, label="thrust f")
    a.axhline(vehicle.f_min, color="r", ls=":", lw=1, label="f_min / f_max")
    a.axhline(vehicle.f_max, color="r", ls=":", lw=1)
    a.set_xlabel("t [s]"), a.set_ylabel("m/s²"), a.set_title("commanded thrust")
    a.legend(fontsize=8)
    a = ax[1, 1]
    a.plot(t, np.hypot(col["wx"], col["wy"]), lw=1, label="‖(ω1, ω2)‖")
    a.plot(t, col["wx"], lw=0.7, alpha=0.7, label="ω1")
    a.plot(t, col["wy"], lw=0.7, alpha=0.7, label="ω2")
    a.plot(t, col["wz"], lw=0.7, alpha=0.7, label="ω3 (yaw)")
    a.axhline(vehicle.omega_max, color="r", ls=":", lw=1, label="ω_max")
    a.set_xlabel("t [s]"), a.set_ylabel("rad/s"), a.set_title("commanded body rates")
    a.legend(fontsize=8)
    a = ax[1, 2]
    a.plot(t, col["cross_track"], lw=1, label="cross-track (or distance to target) [m]")
    a2 = a.twinx()
    a2.semilogy(t, col["solve_us"], "C1.", ms=2, label="flight step [µs]")
    a.set_xlabel("t [s]"), a.set_ylabel("cross-track [m]"), a2.set_ylabel("µs (Python call)")
    a.set_title("cross-track error and per-step time")
    a = ax[2, 0]
    a.plot(t, col["z"], lw=1.2, label="z flown")
    a.plot(t, col["vtp_z"], "k--", lw=0.8, label="VTP / target z")
    a.set_xlabel("t [s]"), a.set_ylabel("z [m]"), a.set_title("altitude")
    a.legend(fontsize=8)
    a = ax[2, 1]
    a.plot(t, np.degrees(col["yaw"]), lw=1.2, label="yaw flown")
    a.plot(t, np.degrees(col["yaw_ref"]), "k--", lw=0.8, label="yaw reference")
    a.set_xlabel("t [s]"), a.set_ylabel("deg"), a.set_title("yaw (z up, 0 = +x, CCW)")
    a.legend(fontsize=8)
    a = ax[2, 2]
    for k, c in enumerate("xyz"):
        a.plot(t, col[f"d{c}"], lw=1, label=f"d_{c}")
    flagged = col["health"] != 0
    if flagged.any():
        a.plot(t[flagged], np.zeros(flagged.sum()), "r|", ms=8, label="health flag raised")
    a.set_xlabel("t [s]"), a.set_ylabel("m/s²"), a.set_title("disturbance estimate")
    a.legend(fontsize=8)
    for a in ax.flat:
        a.grid(alpha=0.3)
    fig.suptitle(f"quadmpc closed loop: {title}")
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    png = out / "flight.png"
    fig.savefig(png, dpi=100)
    plt.close(fig)
    return [png]
