"""Writing one flight to disk: trajectory.csv (documented columns), summary.json, flight.png."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from firmware_sim.closed_loop import COLUMNS

from .plots import plot_flight


def save_flight(flight, out: Path, geometry, vehicle, title: str, **meta) -> dict:
    """geometry: the flown Path (or None for a moving target), for the plot."""
    out.mkdir(parents=True, exist_ok=True)
    np.savetxt(out / "trajectory.csv", flight.rows, delimiter=",", header=",".join(COLUMNS),
               comments="", fmt="%.9g")
    summary = dict(flight.summary, **meta, vehicle=vehicle.to_dict())
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    plot_flight(flight, geometry, vehicle, out, title=title)
    return summary
