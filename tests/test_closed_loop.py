"""Closed loop on the report's three paths (C flight step + simulated quadrotor).

Bounds are the measured values (60 s, default sim vehicle, L = 5 m, float32, smooth cost,
noise-free: line max 0.48 m, circle 0.50 m, sine 0.95 m cross-track after capture at 0.5 m;
infeasible steps <= 1 per flight) with margin; see
docs/closed-loop.md "The report's experiments"."""
import json

import numpy as np
import pytest
from click.testing import CliRunner

from firmware_sim.closed_loop import COLUMNS, fly_path
from firmware_sim.scenarios import (moving_target, moving_target_state, report_path,
                                    report_vehicle)
from quadmpc.controller import Controller
from quadmpc.paths import Circle, Line, Polyline, Sine
from quadmpc.status import GuidanceMode, Health
from quadmpc_tools.cli import main

BOUNDS = {"line": 0.6, "circle": 0.6, "sine": 1.2}


@pytest.mark.parametrize("kind", sorted(BOUNDS))
def test_report_paths_are_captured_and_followed(kind):
    vehicle = report_vehicle()
    path, start = report_path(kind)
    flight = fly_path(path, vehicle, start, L=5.0, duration=40.0)
    s = flight.summary
    assert s["nan_count"] == 0
    assert s["thrust_limit_violations"] == 0 and s["rate_limit_violations"] == 0
    assert s["capture_time_s"] is not None and s["capture_time_s"] < 10.0
    assert s["cross_track_max_m"] < BOUNDS[kind], s
    counts = s["solver_status_counts"]
    assert counts["INVALID_INPUT"] == 0 and counts["MAX_ITER"] == 0
    assert counts["INFEASIBLE"] <= 0.02 * s["steps"], counts
    assert np.all(np.diff(flight.progress) >= 0), "guidance progress must be monotonic"
    # the capture transient (first 0.1 s, big attitude change) may leave the model briefly
    assert s["model_mismatch"]["steps_outside_model"] <= 0.02 * s["steps"]


def test_no_chatter_with_or_without_the_rate_lead():
    """With the carrot target the cruise is an equilibrium of the unconstrained law, so no
    speed bound is active in cruise and the report cost does not alternate its acceleration
    at the bound: with and without the rate lead, at most 2 % of steps relaxed and body-rate
    rms below 1.5 rad/s. The rate lead is optional (default 0). The report cost cruises slower (docs/flight.md)."""
    vehicle = report_vehicle()
    path, start = report_path("circle", 50.0)
    runs = {(cost, lead): fly_path(path, vehicle, start, duration=30.0, cost=cost,
                                   controller_options={"rate_lead": lead}).summary
            for cost in ("report", "smooth") for lead in (0.0, 0.02)}
    for (cost, lead), s in runs.items():
        assert s["thrust_limit_violations"] == s["rate_limit_violations"] == 0
        assert s["solver_status_counts"]["INFEASIBLE"] <= 0.02 * s["steps"], (cost, lead, s)
        assert s["body_rate_rms"] < 1.5, (cost, lead, s["body_rate_rms"])
        if cost == "smooth":
            assert s["cross_track_max_m"] < BOUNDS["circle"], (cost, lead)


def test_open_paths_end_in_hover_and_closed_paths_count_laps():
    vehicle = report_vehicle()
    path, start = report_path("line", 50.0)
    flight = fly_path(path, vehicle, start, L=5.0, duration=60.0)
    assert flight.summary["path_completed"] and flight.modes[-1] == 2   # GuidanceMode.END
    path, start = report_path("circle", 8.0)     # 50 m lap at <= 3 m/s
    flight = fly_path(path, vehicle, start, L=3.0, duration=25.0)
    assert flight.summary["path_completed"]
    assert flight.progress[-1] > path.length


def test_moving_target_is_chased():
    """With the target's velocity and acceleration as feed-forward the lag is ~1 cm
    (position only it is ~1.1 m: tests/test_flight_loop.py)."""
    flight = fly_path(None, report_vehicle(), (0.0, 0.0, 2.0), duration=20.0,
                      target_fn=moving_target_state, capture_m=1.0)
    s = flight.summary
    assert s["capture_time_s"] is not None and s["cross_track_max_m"] < 1.2
    after = flight.rows[flight.rows[:, 0] >= 10.0, COLUMNS.index("cross_track")]
    assert after.max() < 0.1, after.max()
    assert set(flight.modes) == {4}
    vtp = flight.rows[:, [COLUMNS.index(c) for c in ("vtp_x", "vtp_y", "vtp_z")]]
    np.testing.assert_allclose(vtp[10], moving_target(10 * 0.08), atol=1e-5)


def test_target_mode_rejects_bad_target_and_pathless_step():
    ctrl = Controller(report_vehicle(), None)
    state = (np.zeros(3), np.zeros(3), np.zeros(3), np.eye(3))
    with pytest.raises(ValueError, match="target"):
        ctrl.step(*state)
    with pytest.raises(ValueError, match="target"):
        ctrl.step(*state, target=(0, np.nan, 0))
    cmd = ctrl.step(*state, target=(1.0, 0.0, 0.0))
    assert cmd.status.name == "SOLVED" and cmd.jerk[0] > 0


def test_cli_sim_writes_outputs(tmp_path):
    res = CliRunner().invoke(main, ["sim", "--path", "sine", "--duration", "8", "--wind", "1",
                                    "--wind-mean", "1", "0", "0", "--thrust-scale", "1.05",
                                    "--rate-lag", "0.02", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    header = (tmp_path / "trajectory.csv").read_text().splitlines()[0]
    assert header.split(",") == COLUMNS
    summary = json.loads((tmp_path / "summary.json").read_text())
    for key in ("cross_track_rms_m", "cross_track_max_m", "capture_time_s", "path_completed",
                "thrust_limit_violations", "rate_limit_violations", "solver_status_counts",
                "solve_time_median_us", "model_mismatch", "real_time_factor"):
        assert key in summary
    assert (tmp_path / "flight.png").stat().st_size > 20_000
    rows = np.loadtxt(tmp_path / "trajectory.csv", delimiter=",", skiprows=1)
    assert np.all(np.isfinite(rows))


def test_cli_experiments_smoke(tmp_path):
    res = CliRunner().invoke(main, ["experiments", "--duration", "4", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    results = json.loads((tmp_path / "experiments.json").read_text())
    assert set(results) == {f"{k}_{c}" for k in ("line", "sine", "circle")
                            for c in ("report", "smooth")} | {"moving_target"}
    assert all((tmp_path / f"compare_{k}.png").exists() for k in ("line", "sine", "circle"))


def test_cli_rejects_bad_arguments(tmp_path):
    runner = CliRunner()
    res = runner.invoke(main, ["sim", "--path", "waypoints", "--out", str(tmp_path)])
    assert res.exit_code != 0 and "--waypoints" in res.output
    res = runner.invoke(main, ["sim", "--lookahead", "-1", "--out", str(tmp_path)])
    assert res.exit_code != 0 and "lookahead" in res.output
    res = runner.invoke(main, ["sim", "--thrust-scale", "0", "--out", str(tmp_path)])
    assert res.exit_code != 0 and "thrust_scale" in res.output


RECOVERY_L = 2.0
RECOVERY = {   # path, start 3 L off it (outside the circle; right of the others)
    "line": (Line((0, 0, 2), (1, 0, 0), 200.0), (5.0, -3 * RECOVERY_L, 2.0)),
    "circle": (Circle((0, 0, 2), 10.0), (10.0 + 3 * RECOVERY_L, 0.0, 2.0)),
    "polyline": (Polyline([[0, 0, 2], [40, 0, 2], [40, 40, 2], [80, 40, 2]]),
                 (5.0, -3 * RECOVERY_L, 2.0)),
    "sine": (Sine((0, 0, 2), (1, 0, 0), 3.0, 40.0, 200.0),
             (30.0, -3.0 - 3 * RECOVERY_L, 2.0)),          # below a trough
}


@pytest.mark.parametrize("kind", sorted(RECOVERY))
def test_recovery_from_3L_off_the_path(kind):
    """Started 3 L from the path: guidance mode RECOVERING (health RECOVERING) while beyond
    L, progress rising on every step from the first (no freeze), captured (INTERSECT) and
    never RECOVERING again, no relaxed axis."""
    path, start = RECOVERY[kind]
    flight = fly_path(path, report_vehicle(), start, L=RECOVERY_L, duration=12.0)
    modes = np.array(flight.modes)
    progress = np.array(flight.progress)
    health = flight.rows[:, COLUMNS.index("health")].astype(int)
    recovering = int(GuidanceMode.RECOVERING)
    assert flight.rows[0, COLUMNS.index("cross_track")] >= 3 * RECOVERY_L - 1e-6
    assert modes[0] == recovering
    captured = int(np.flatnonzero(modes != recovering)[0])
    print(f"\n  {kind}: captured (cross-track <= L) after {captured * flight.dt:.2f} s")
    assert captured * flight.dt < 4.0
    assert np.all(modes[captured:] == int(GuidanceMode.INTERSECT))
    assert np.all(np.diff(progress[1:captured + 1]) > 0), "progress froze while recovering"
    assert np.all(np.diff(progress) >= 0)
    assert np.array_equal((health & int(Health.RECOVERING)) != 0, modes == recovering)
    s = flight.summary
    assert s["solver_status_counts"]["INFEASIBLE"] <= 5, s["solver_status_counts"]
    assert s["thrust_limit_violations"] == s["rate_limit_violations"] == 0
    assert s["capture_time_s"] is not None and s["capture_time_s"] < 6.0
