"""`quadmpc campaign` (firmware_sim/campaign/, quadmpc_tools/campaign_cmd.py): a short seeded
campaign (24 flights x 15 s, 2 workers: every path kind on every airframe once) must have no
NaN, no commanded limit violation, no INVALID_INPUT step and no exception, write its outputs,
and be reproducible: same seed -> identical flights.csv (except the timing columns), `--only`
reproduces a row, the worker count does not matter, and `--resume` completes an interrupted
campaign into the same flights. Each flight flies its own airframe's limits; the Dask backend
is tests/test_campaign_dask.py."""
import csv
import dataclasses
import io
import json
import math

import pytest
from click.testing import CliRunner

from firmware_sim import campaign as cp
from firmware_sim import scenarios as sc
from firmware_sim.campaign import run as cp_run
from firmware_sim.closed_loop import COLUMNS as ROW_COLUMNS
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


#: built once per run: with pytest-xdist the tests using them share a worker (conftest.py)
BUILT_ONCE = ("two_workers",)   # the two-worker campaign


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
    assert a["status_counts"]["INVALID_INPUT"] == 0 and a["flights_with_invalid_input"] == 0
    assert not agg["failed"] and agg["fail_reasons"] == []
    assert res.exit_code == 0, res.output


def test_outputs_written(two_workers):
    out, res = two_workers
    rows = _rows((out / "flights.csv").read_text())
    assert [int(r["index"]) for r in rows] == list(range(FLIGHTS))
    assert list(rows[0]) == list(cp.COLUMNS)
    # round-robin kinds: every path type is flown, equally often
    kinds = [r["kind"] for r in rows]
    assert {k: kinds.count(k) for k in cp.KINDS} == {k: FLIGHTS // 6 for k in cp.KINDS}
    # ... and every kind on every airframe: 24 flights are the full cross
    assert sorted((r["airframe"], r["kind"]) for r in rows) == sorted(
        (a, k) for a in cp.AIRFRAMES for k in cp.KINDS)
    # the health flags are counted per flight, one column each
    assert all(f"health_{h}" in rows[0] for h in cp.HEALTH)
    agg = json.loads((out / "campaign.json").read_text())
    for key in ("capture_rate", "cross_track_rms_m", "cross_track_max_m", "diverged",
                "nan_count", "thrust_limit_violations", "rate_limit_violations",
                "status_counts"):
        assert key in agg["all"], key
    assert agg["flights"] == FLIGHTS and agg["workers"] == 2 and agg["seed"] == SEED
    assert agg["wall_time_s"] > 0 and agg["real_time_factor"] > 0
    assert sum(agg["all"]["status_counts"].values()) == sum(int(r["steps"]) for r in rows)
    assert set(agg["by_kind"]) == set(cp.KINDS)
    assert list(agg["by_airframe"]) == list(cp.AIRFRAMES)
    assert set(agg["airframes"]) == set(cp.AIRFRAMES)
    assert agg["flights_per_s_per_worker"] > 0 and agg["flown"] == FLIGHTS
    assert sum(agg["all"]["health_counts"].values()) == sum(
        int(r[f"health_{h}"]) for r in rows for h in cp.HEALTH)
    md = (out / "campaign.md").read_text()
    assert md.count("\n| ") >= 2 + len(cp.KINDS) and "**all**" in md
    assert "**all**" in res.output                          # the table is also printed
    for name in ("crosstrack_hist.png", "capture_time.png", "status_counts.png",
                 "airframes.png"):
        assert (out / name).stat().st_size > 10_000, name


def test_same_seed_same_flights_and_worker_count_does_not_matter(two_workers, tmp_path):
    """Another run, in this process, gives the 2-worker run's flights (and so does a resumed
    one and the Dask backend: below and tests/test_campaign_dask.py)."""
    out2, _ = two_workers
    ref = (out2 / "flights.csv").read_text()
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
    seen = {a: [] for a in cp.AIRFRAMES}
    for i in range(0, 240):
        s = cp.flight_spec(123, i, L)
        assert s.kind == cp.KINDS[i % len(cp.KINDS)]
        assert s.airframe == cp.AIRFRAMES[(i // len(cp.KINDS)) % len(cp.AIRFRAMES)]
        vehicle = sc.airframe(s.airframe)[0]
        seen[s.airframe].append(s)
        assert 0.0 <= s.start_offset_m <= L
        assert abs(math.hypot(*s.start_direction) - 1.0) < 1e-12
        assert 0.0 <= s.wind_mean_mps <= 3.0 and 0.0 <= s.gust_std_mps <= 2.0
        # thrust scale from 1.1 g / f_max of the flight's own airframe to 1.3
        assert 1.1 * vehicle.g / vehicle.f_max <= s.thrust_scale <= 1.3
        assert s.rate_lag_tau_s == 0.0 or cp.RATE_LAG_MIN <= s.rate_lag_tau_s <= 0.06
        assert cp.DRAG_RANGE[0] <= s.drag_coeff <= cp.DRAG_RANGE[1]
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
    # the ranges are covered, not just respected: 60 flights per airframe
    for a, specs in seen.items():
        lo, hi = cp.thrust_scale_range(sc.airframe(a)[0])
        ts = [s.thrust_scale for s in specs]
        assert min(ts) < lo + 0.2 * (hi - lo) and max(ts) > hi - 0.2 * (hi - lo), a
        lags = [s.rate_lag_tau_s for s in specs]
        assert max(lags) > 0.048, a
    assert any(s.rate_lag_tau_s == 0.0 for v in seen.values() for s in v)


def test_every_flight_flies_the_limits_of_its_own_airframe(monkeypatch):
    """The controller's Vehicle and the plant's limits are the airframe's; the plant's lag,
    drag and thrust scale are the flight's draws."""
    seen = []
    real = cp_run.fly_path

    def spy(path, vehicle, start, **kw):
        seen.append((vehicle, kw["params"]))
        return real(path, vehicle, start, **kw)

    monkeypatch.setattr(cp_run, "fly_path", spy)
    settings = cp.Settings(seed=3, duration=0.5)
    for index in range(0, 24, 6):                   # one line flight per airframe
        spec = cp.spec_of(settings, index)
        rec, flight = cp.fly_record(settings, index)
        vehicle, params = seen[-1]
        assert vehicle == sc.airframe(spec.airframe)[0], spec.airframe
        assert (params.f_min, params.f_max, params.omega_max, params.g) == (
            vehicle.f_min, vehicle.f_max, vehicle.omega_max, vehicle.g)
        assert (params.rate_lag_tau, params.drag_coeff, params.thrust_scale) == (
            spec.rate_lag_tau_s, spec.drag_coeff, spec.thrust_scale)
        assert rec["airframe"] == spec.airframe and not rec["error"]
        assert rec["thrust_to_weight"] == pytest.approx(
            spec.thrust_scale * vehicle.f_max / vehicle.g)
        assert {h: rec[f"health_{h}"] for h in cp.HEALTH} == flight.summary["health_counts"]
    assert [s.airframe for s in map(lambda i: cp.spec_of(settings, i), range(0, 24, 6))] \
        == list(cp.AIRFRAMES)
    # --airframe restricts the round-robin; --vehicle flies one vehicle everywhere
    only = cp.Settings(seed=3, airframes=("crazyflie",))
    assert {cp.spec_of(only, i).airframe for i in range(12)} == {"crazyflie"}
    custom = sc.airframe("slow")[0].to_dict()
    spec = cp.spec_of(cp.Settings(seed=3, vehicle=custom), 0)
    assert spec.airframe == cp.CUSTOM_AIRFRAME
    assert cp.vehicle_of(spec, cp.Settings(vehicle=custom)) == sc.airframe("slow")[0]


def test_invalid_input_steps_never_track_and_fail_the_campaign(monkeypatch, tmp_path):
    """A refused step (INVALID_INPUT) reports cross-track 0: it must not capture, and any
    flight with one fails the campaign (the vehicle was not being controlled)."""
    settings = cp.Settings(seed=SEED, duration=6.0)
    rec, flight = cp.fly_record(settings, 1)
    assert rec["captured"] and not rec["invalid_input"]
    k = len(flight.statuses)
    bad = dataclasses.replace(flight, statuses=["INVALID_INPUT"] * k, rows=flight.rows.copy())
    bad.rows[:, ROW_COLUMNS.index("cross_track")] = 0.0
    bad.summary = dict(flight.summary, solver_status_counts={
        "SOLVED": 0, "INFEASIBLE": 0, "MAX_ITER": 0, "INVALID_INPUT": k})
    spec = cp.spec_of(settings, 1)
    vehicle = cp.vehicle_of(spec, settings)
    brec = cp.record_from_flight(spec, bad, vehicle, settings.L, settings.capture_m)
    assert not brec["captured"] and brec["cross_track_rms_m"] is None
    assert brec["invalid_input"] and brec["status_INVALID_INPUT"] == k
    agg = cp.aggregate([rec, brec], settings, 1.0, 1)
    assert agg["failed"] and "INVALID_INPUT" in " ".join(agg["fail_reasons"])
    assert agg["all"]["flights_with_invalid_input"] == 1
    assert agg["all"]["captured"] == 1
    assert "FAIL" in cp.markdown(agg)

    real = cp.run_flight

    def poisoned(task):
        r = real(task)
        if task[1] == 1:
            r.update(status_INVALID_INPUT=1, invalid_input=True)
        return r

    monkeypatch.setattr(cp_run, "run_flight", poisoned)
    res = CliRunner().invoke(campaign, ["--flights", "2", "--duration", "2", "--workers", "1",
                                        "--quiet", "--out", str(tmp_path)])
    assert res.exit_code == 1 and "FAIL" in res.output and "INVALID_INPUT" in res.output, \
        res.output


def test_resume_flies_only_the_missing_indices_into_the_same_flights(two_workers, tmp_path):
    """An interrupted campaign (records.jsonl cut after 19 flights, mid-line) resumes into
    the flights.csv of the uninterrupted run; --resume with a larger --flights extends it."""
    out2, _ = two_workers
    ref = _strip_timing(_rows((out2 / "flights.csv").read_text()))
    lines = (out2 / "records.jsonl").read_text().splitlines(keepends=True)
    assert len(lines) == 1 + FLIGHTS
    out = tmp_path / "resumed"
    out.mkdir()
    (out / "records.jsonl").write_text("".join(lines[:20]) + lines[20][:40])  # killed mid-line
    res = _run(out, "--workers", "2", "--resume")
    assert res.exit_code == 0, res.output
    assert f"19 of {FLIGHTS} flights already" in res.output
    assert _strip_timing(_rows((out / "flights.csv").read_text())) == ref
    agg = json.loads((out / "campaign.json").read_text())
    assert (agg["flown"], agg["resumed"]) == (FLIGHTS - 19, 19)
    assert len((out / "records.jsonl").read_text().splitlines()) == 1 + FLIGHTS
    # nothing left to fly: the outputs are rebuilt from the records alone
    res = _run(out, "--workers", "2", "--resume")
    assert res.exit_code == 0 and f"{FLIGHTS} of {FLIGHTS} flights already" in res.output
    assert _strip_timing(_rows((out / "flights.csv").read_text())) == ref
    # a longer campaign extends a shorter one: only the new index is flown
    res = CliRunner().invoke(campaign, [*BASE, "--out", str(out), "--flights",
                                        str(FLIGHTS + 1), "--workers", "1", "--resume"])
    assert res.exit_code == 0 and f"{FLIGHTS} of {FLIGHTS + 1} flights already" in res.output
    longer = _strip_timing(_rows((out / "flights.csv").read_text()))
    assert longer[:FLIGHTS] == ref and len(longer) == FLIGHTS + 1
    # other settings: refused, naming what differs
    res = CliRunner().invoke(campaign, ["--flights", str(FLIGHTS), "--duration", "9",
                                        "--seed", str(SEED), "--quiet", "--resume",
                                        "--out", str(out)])
    assert res.exit_code == 2 and "duration" in res.output, res.output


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
