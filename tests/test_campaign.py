"""`quadmpc campaign` (firmware_sim/campaign/, quadmpc_tools/campaign_cmd.py): a short seeded
campaign (24 flights x 15 s, 2 workers) must have no NaN, no commanded limit violation and no
exception, write its outputs, and be reproducible: same seed -> identical flights.csv (except
the timing columns), `--only` reproduces a row, and the worker count does not matter."""
import csv
import io
import json
import math

import pytest
from click.testing import CliRunner

from firmware_sim import campaign as cp
from firmware_sim.campaign import run as cp_run
from quadmpc_tools.campaign_cmd import campaign

FLIGHTS, DURATION, SEED = 24, 15.0, 7
BASE = ["--flights", str(FLIGHTS), "--duration", str(DURATION), "--seed", str(SEED), "--quiet"]


def _run(out, *extra):
    res = CliRunner().invoke(campaign, [*BASE, "--out", str(out), *extra])
    return res


def _rows(text):
    return list(csv.DictReader(io.StringIO(text)))


def _strip_timing(rows):
    return [{k: v for k, v in r.items() if k not in cp.TIMING_COLUMNS} for r in rows]


@pytest.fixture(scope="module")
def two_workers(tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign_w2")
    res = _run(out, "--workers", "2")
    return out, res


def test_short_campaign_has_no_nan_no_limit_violation_no_error(two_workers):
    out, res = two_workers
    agg = json.loads((out / "campaign.json").read_text())
    a = agg["all"]
    assert a["nan_count"] == 0, a
    assert a["thrust_limit_violations"] == 0 and a["rate_limit_violations"] == 0, a
    assert a["errors"] == 0, [r["error"] for r in _rows((out / "flights.csv").read_text())
                              if r["error"]]
    assert a["status_counts"]["INVALID_INPUT"] == 0
    assert not agg["failed"]
    assert res.exit_code == 0, res.output


def test_outputs_written(two_workers):
    out, res = two_workers
    rows = _rows((out / "flights.csv").read_text())
    assert [int(r["index"]) for r in rows] == list(range(FLIGHTS))
    assert list(rows[0]) == list(cp.COLUMNS)
    # round-robin kinds: every path type is flown, equally often
    kinds = [r["kind"] for r in rows]
    assert {k: kinds.count(k) for k in cp.KINDS} == {k: FLIGHTS // 6 for k in cp.KINDS}
    agg = json.loads((out / "campaign.json").read_text())
    for key in ("capture_rate", "cross_track_rms_m", "cross_track_max_m", "diverged",
                "nan_count", "thrust_limit_violations", "rate_limit_violations",
                "status_counts"):
        assert key in agg["all"], key
    assert agg["flights"] == FLIGHTS and agg["workers"] == 2 and agg["seed"] == SEED
    assert agg["wall_time_s"] > 0 and agg["real_time_factor"] > 0
    assert sum(agg["all"]["status_counts"].values()) == sum(int(r["steps"]) for r in rows)
    assert set(agg["by_kind"]) == set(cp.KINDS)
    md = (out / "campaign.md").read_text()
    assert md.count("\n| ") >= 2 + len(cp.KINDS) and "**all**" in md
    assert "**all**" in res.output                          # the table is also printed
    for name in ("crosstrack_hist.png", "capture_time.png", "status_counts.png"):
        assert (out / name).stat().st_size > 10_000, name


def test_same_seed_same_flights_and_worker_count_does_not_matter(two_workers, tmp_path):
    out2, _ = two_workers
    ref = (out2 / "flights.csv").read_text()
    again = tmp_path / "again"
    res = _run(again, "--workers", "2")
    assert res.exit_code == 0, res.output
    assert _strip_timing(_rows((again / "flights.csv").read_text())) == _strip_timing(_rows(ref))
    serial = tmp_path / "serial"
    res = _run(serial, "--workers", "1")
    assert res.exit_code == 0, res.output
    assert _strip_timing(_rows((serial / "flights.csv").read_text())) == _strip_timing(_rows(ref))
    assert json.loads((serial / "campaign.json").read_text())["workers"] == 1


def test_only_reproduces_a_row(two_workers, tmp_path):
    out2, _ = two_workers
    rows = {int(r["index"]): r for r in _rows((out2 / "flights.csv").read_text())}
    for index in (5, 13):                       # a parametric and a circle flight
        res = CliRunner().invoke(campaign, ["--seed", str(SEED), "--duration", str(DURATION),
                                            "--only", str(index), "--out", str(tmp_path)])
        assert res.exit_code == 0, res.output
        row = _rows("\n".join(res.output.splitlines()[:2]) + "\n")     # header + the row
        assert _strip_timing(row) == _strip_timing([rows[index]])
        doc = json.loads((tmp_path / f"flight_{index}.json").read_text())
        assert doc["spec"]["index"] == index and doc["spec"]["seed"] == SEED
        assert (tmp_path / f"trajectory_{index}.csv").stat().st_size > 1000


def test_other_seed_other_flights(two_workers):
    a = cp.flight_spec(SEED, 3)
    b = cp.flight_spec(SEED + 1, 3)
    assert a.kind == b.kind and a.path != b.path
    assert cp.flight_spec(SEED, 3) == a                    # pure function of (seed, index)


def test_spec_distributions_stay_in_their_ranges():
    L = 5.0
    for i in range(0, 240):
        s = cp.flight_spec(123, i, L)
        assert s.kind == cp.KINDS[i % len(cp.KINDS)]
        assert 0.0 <= s.start_offset_m <= L
        assert abs(math.hypot(*s.start_direction) - 1.0) < 1e-12
        assert 0.0 <= s.wind_mean_mps <= 3.0 and 0.0 <= s.gust_std_mps <= 2.0
        assert 0.9 <= s.thrust_scale <= 1.1
        assert s.rate_lag_tau_s == 0.0 or cp.RATE_LAG_MIN <= s.rate_lag_tau_s <= 0.05
        assert 0.0 <= s.noise_scale <= 2.0
        d = s.derived
        if s.kind == "circle":
            assert 20.0 <= d["radius_m"] <= 60.0
        if s.kind.startswith("polyline"):
            assert 4 <= d["n_waypoints"] <= 8
            assert d["closed"] == (s.kind == "polyline_closed")
        if s.kind == "parametric":
            assert d["closed"] and s.variant in ("figure8", "lissajous32")
        # the start really is start_offset_m off the path (within the path's sampling)
        path = cp.build_path(s.kind, s.path)
        start = cp.start_position(s, path)
        if s.kind in ("line", "circle"):
            pts = path.sample(4000)
            dist = min(math.dist(start, p) for p in pts)
            assert dist <= s.start_offset_m + 0.05


def test_any_nan_or_limit_violation_fails_the_exit_code(monkeypatch, tmp_path):
    real = cp.run_flight

    def poisoned(task):
        rec = real(task)
        if task[1] == 1:
            rec["thrust_limit_violations"] = 1
        return rec

    monkeypatch.setattr(cp_run, "run_flight", poisoned)
    res = CliRunner().invoke(campaign, ["--flights", "2", "--duration", "2", "--workers", "1",
                                        "--quiet", "--out", str(tmp_path)])
    assert res.exit_code == 1, res.output
    assert "FAIL" in res.output
    agg = json.loads((tmp_path / "campaign.json").read_text())
    assert agg["failed"] and agg["all"]["thrust_limit_violations"] == 1

    rec = dict(real((cp.Settings(duration=2.0), 0)), nan_count=3)
    agg = cp.aggregate([rec], cp.Settings(duration=2.0), 1.0, 1)
    assert agg["failed"] and agg["all"]["nan_count"] == 3


def test_exception_in_a_flight_is_recorded_not_raised(monkeypatch):
    def boom(spec, settings):
        raise RuntimeError("plant exploded")

    monkeypatch.setattr(cp_run, "simulate", boom)
    rec = cp.run_flight((cp.Settings(duration=2.0), 4))
    assert rec["error"] == "RuntimeError: plant exploded" and rec["diverged"]
    agg = cp.aggregate([rec], cp.Settings(duration=2.0), 1.0, 1)
    assert agg["failed"] and agg["all"]["errors"] == 1
