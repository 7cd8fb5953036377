"""Writing one flight to disk: trajectory.csv (documented columns), summary.json (strict
JSON: null, never NaN), flight.png. Callers write into a ``RunOutput`` staging directory so
that a run's files appear together or not at all (quadmpc_tools/outputs.py)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from firmware_sim.closed_loop import COLUMNS

from .outputs import write_json
from .plots import plot_flight


def save_flight(flight, out: Path, geometry, vehicle, title: str, **meta) -> dict:
    """geometry: the flown Path (or None for a moving target), for the plot."""
    out.mkdir(parents=True, exist_ok=True)
    np.savetxt(out / "trajectory.csv", flight.rows, delimiter=",", header=",".join(COLUMNS),
               comments="", fmt="%.9g")
    summary = dict(flight.summary, **meta, vehicle=vehicle.to_dict())
    write_json(out / "summary.json", summary)
    if len(flight.rows):
        plot_flight(flight, geometry, vehicle, out, title=title)
    return summary
