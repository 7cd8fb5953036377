"""Closed loop on the report's three paths (C flight step + simulated quadrotor).

Bounds are the measured values (line: max 0.9 m, circle 2.9 m, sine 2.6 m cross-track after
capture, default sim vehicle, L = 5 m, float32) with ~35 % margin; see README."""
import json

import numpy as np
import pytest
from click.testing import CliRunner

from firmware_sim.closed_loop import COLUMNS, fly
from quadmpc.cli import DEFAULT_VEHICLE, build_path, main

BOUNDS = {"line": 1.2, "circle": 4.0, "sine": 3.5}


@pytest.mark.parametrize("kind", sorted(BOUNDS))
def test_report_paths_are_captured_and_followed(kind):
    vehicle = DEFAULT_VEHICLE()
    path, start = build_path(kind, 50.0, None, 2.0)
    flight = fly(path, vehicle, start, L=5.0, duration=40.0)
    s = flight.summary
    assert s["nan_count"] == 0
    assert s["thrust_limit_violations"] == 0 and s["rate_limit_violations"] == 0
    assert s["capture_time_s"] is not None and s["capture_time_s"] < 5.0
    assert s["cross_track_max_m"] < BOUNDS[kind], s
    assert s["solver_status_counts"]["INVALID_INPUT"] == 0
    assert s["solver_status_counts"]["MAX_ITER"] == 0


def test_open_line_ends_in_hover():
    vehicle = DEFAULT_VEHICLE()
    path, start = build_path("line", 50.0, None, 2.0)
    flight = fly(path, vehicle, start, L=5.0, duration=60.0)
    assert flight.summary["path_completed"]
    assert flight.modes[-1] == 2


def test_cli_sim_writes_outputs(tmp_path):
    res = CliRunner().invoke(main, ["sim", "--path", "sine", "--duration", "8",
                                    "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    header = (tmp_path / "trajectory.csv").read_text().splitlines()[0]
    assert header.split(",") == COLUMNS
    summary = json.loads((tmp_path / "summary.json").read_text())
    for key in ("cross_track_rms_m", "cross_track_max_m", "capture_time_s", "path_completed",
                "thrust_limit_violations", "rate_limit_violations", "solver_status_counts",
                "solve_time_median_us"):
        assert key in summary
    assert (tmp_path / "flight.png").stat().st_size > 20_000
    rows = np.loadtxt(tmp_path / "trajectory.csv", delimiter=",", skiprows=1)
    assert np.all(np.isfinite(rows))


def test_cli_rejects_bad_arguments(tmp_path):
    runner = CliRunner()
    res = runner.invoke(main, ["sim", "--path", "waypoints", "--out", str(tmp_path)])
    assert res.exit_code != 0 and "--waypoints" in res.output
    res = runner.invoke(main, ["sim", "--lookahead", "-1", "--out", str(tmp_path)])
    assert res.exit_code != 0 and "lookahead" in res.output
