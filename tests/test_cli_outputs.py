"""Output transactions, honest completion, campaign and bench options (docs/reliability.md,
"Outputs, completion, campaign and bench options").

* every command that writes into ``--out`` checks every destination first (a name taken by a
  directory or by anything that is not a regular file is a usage error naming it), stages
  beside ``--out`` and moves all outputs in or none; ``--out ''`` is a usage error; one run
  per ``--out`` (``.quadmpc.lock``, with the stale rule);
* ``path_completed`` needs capture, the end reached and the arc covered by the track;
* ``campaign`` refuses what ``sim`` refuses, checks its scheduler address, bounds its workers
  and reads ``--resume`` records line by line; ``bench`` takes seeds 0..2^32-1.
"""
from __future__ import annotations

import json
import os
import re
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from quadmpc_tools import outputs
from quadmpc_tools.cli import main
from quadmpc_tools.outputs import LOCK_NAME, STAGING_PREFIX, RunOutput

SETTINGS = settings(max_examples=12, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])
GOOD_VEHICLE = {"f_min": 5.0, "f_max": 20.0, "omega_max": 20.0, "v_max_xy": 3.0,
                "v_max_z": 2.0}
CAMPAIGN = ["campaign", "--flights", "2", "--duration", "0.16", "--workers", "1", "--quiet"]


def _invoke(argv):
    result = CliRunner().invoke(main, [str(a) for a in argv])
    crashed = result.exception is not None and not isinstance(result.exception, SystemExit)
    assert not crashed, f"uncaught {type(result.exception).__name__}: {result.exception}"
    assert "Traceback" not in result.output
    return result


def _usage_error(argv, match: str):
    result = _invoke(argv)
    assert result.exit_code == 2, f"{argv}: exit {result.exit_code}\n{result.output}"
    errors = [line for line in result.output.splitlines() if "rror" in line]
    assert len(errors) == 1, result.output
    assert re.search(match, errors[0], re.IGNORECASE), result.output
    return result


def _snapshot(directory: Path) -> dict:
    return {str(p.relative_to(directory)): (p.read_bytes() if p.is_file() else p.is_dir())
            for p in sorted(directory.rglob("*"))}


def _no_staging_left(*dirs: Path) -> None:
    for d in dirs:
        if d.is_dir():
            left = [p.name for p in d.iterdir() if p.name.startswith(STAGING_PREFIX)]
            assert not left, left


# ------------------------------------------------------------------ --out ''

@pytest.mark.parametrize("argv", [
    ["sim", "--out", ""],
    ["experiments", "--out", ""],
    ["campaign", "--out", ""],
    ["codegen", "--packaged", "--out", ""],
    ["codegen", "--name", "m", "--horizon", "5", "--dt", "0.1", "--out", ""],
], ids=["sim", "experiments", "campaign", "codegen-packaged", "codegen"])
def test_empty_out_is_a_usage_error(tmp_path, monkeypatch, argv):
    monkeypatch.chdir(tmp_path)
    _usage_error(argv, r"--out.*empty")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", ["bench", "peers"])
def test_empty_out_is_a_usage_error_of_the_argparse_commands(tmp_path, monkeypatch, command):
    monkeypatch.chdir(tmp_path)
    result = _invoke([command, "--out", ""])
    assert result.exit_code == 2 and "empty" in result.output, result.output
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ destinations

def _make_obstacle(path: Path, kind: str) -> None:
    if kind == "directory":
        path.mkdir()
        (path / "keep").write_text("x")
    elif kind == "fifo":
        os.mkfifo(path)
    elif kind == "dangling-link":
        path.symlink_to(path.parent / "nowhere")
    elif kind == "link-to-directory":
        (path.parent / "elsewhere").mkdir(exist_ok=True)
        path.symlink_to(path.parent / "elsewhere")


@SETTINGS
@given(name=st.sampled_from(["trajectory.csv", "summary.json", "flight.png"]),
       kind=st.sampled_from(["directory", "fifo", "dangling-link", "link-to-directory"]))
def test_sim_refuses_a_taken_destination_and_changes_nothing(tmp_path_factory, name, kind):
    base = tmp_path_factory.mktemp("dest")
    out = base / "out"
    out.mkdir()
    for other in ("trajectory.csv", "summary.json", "flight.png"):
        if other != name:
            (out / other).write_text(f"old {other}")
    _make_obstacle(out / name, kind)
    before = {p.name: os.lstat(p).st_mtime_ns for p in out.iterdir()}
    _usage_error(["sim", "--duration", "0.16", "--out", out], re.escape(name))
    assert {p.name: os.lstat(p).st_mtime_ns for p in out.iterdir()} == before
    for other in ("trajectory.csv", "summary.json", "flight.png"):
        if other != name:
            assert (out / other).read_text() == f"old {other}"
    assert not (out / LOCK_NAME).exists()
    _no_staging_left(base, out)


def test_sim_summary_json_a_directory_is_refused_before_flying(tmp_path):
    """The measured case: an existing summary.json that is a directory."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "flight.png").write_bytes(b"old figure")
    (out / "summary.json").mkdir()
    _usage_error(["sim", "--out", out], r"summary\.json is a directory")
    assert (out / "flight.png").read_bytes() == b"old figure"


@pytest.mark.parametrize("taken, kind", [
    ("line_report", "file"),            # a run's directory taken by a file
    ("experiments.md", "directory"),
    ("compare_line.png", "fifo"),
])
def test_experiments_refuses_a_taken_destination_before_flying(tmp_path, taken, kind):
    out = tmp_path / "out"
    out.mkdir()
    (out / "experiments.json").write_text("old")
    if kind == "file":
        (out / taken).write_text("a file")
    else:
        _make_obstacle(out / taken, kind)
    before = _snapshot(out) if kind != "fifo" else None
    _usage_error(["experiments", "--duration", "1", "--out", out], re.escape(taken))
    if before is not None:
        assert _snapshot(out) == before
    assert (out / "experiments.json").read_text() == "old"
    _no_staging_left(tmp_path, out)


@pytest.mark.parametrize("taken", ["records.jsonl", "flights.csv", "campaign.md"])
def test_campaign_refuses_a_taken_destination(tmp_path, taken):
    out = tmp_path / "out"
    out.mkdir()
    (out / taken).mkdir()
    _usage_error([*CAMPAIGN, "--out", out], re.escape(taken))
    assert sorted(p.name for p in out.iterdir()) == [taken]


# ------------------------------------------------------------------ the transaction itself

names_strategy = st.lists(st.sampled_from(["a.txt", "b.json", "sub/c.csv", "sub/d.png",
                                           "e.md"]), min_size=1, max_size=5, unique=True)


@SETTINGS
@given(names=names_strategy, old=st.lists(st.booleans(), min_size=5, max_size=5),
       fail_at=st.integers(0, 9))
def test_commit_moves_all_or_nothing(tmp_path_factory, monkeypatch, names, old, fail_at):
    """A failure at any rename of the commit leaves every old file in place and no new one."""
    base = tmp_path_factory.mktemp("commit")
    out = base / "out"
    out.mkdir()
    for name, keep in zip(names, old):
        if keep:
            (out / name).parent.mkdir(parents=True, exist_ok=True)
            (out / name).write_text(f"old {name}")
    before = _snapshot(out)
    real_replace = os.replace
    calls = {"n": 0}

    def replace(src, dst):
        calls["n"] += 1
        if calls["n"] == fail_at + 1:
            raise OSError(28, "No space left on device")
        return real_replace(src, dst)

    run = RunOutput(out, expected=tuple(names)).open()
    for name in names:
        run.path(name).write_text(f"new {name}")
    monkeypatch.setattr(outputs.os, "replace", replace)
    try:
        run.commit()
        committed = True
    except Exception as exc:              # noqa: BLE001 - the click exception of a failure
        assert "No space left" in str(exc) or "no space" in str(exc).lower()
        committed = False
    finally:
        monkeypatch.setattr(outputs.os, "replace", real_replace)
        run.abort()
    after = _snapshot(out)
    if committed:
        for name in names:
            assert (out / name).read_text() == f"new {name}"
    else:
        # directories of the outputs may have been made; every file is as it was
        assert {k: v for k, v in after.items() if v is not True} == \
            {k: v for k, v in before.items() if v is not True}
    assert not (out / LOCK_NAME).exists()
    _no_staging_left(base, out)


def test_staging_is_beside_out_and_removed(tmp_path):
    out = tmp_path / "out"
    with RunOutput(out, expected=("x.txt",)) as run:
        assert run.staging.parent == tmp_path and run.staging.name.startswith(STAGING_PREFIX)
        assert (out / LOCK_NAME).is_file()
        holder = json.loads((out / LOCK_NAME).read_text())
        assert holder == {"pid": os.getpid(), "host": socket.gethostname()}
        run.path("x.txt").write_text("x")
    assert not out.exists()                  # not committed: the directory it made is gone
    _no_staging_left(tmp_path)


def test_a_non_utf8_out_name_works(tmp_path):
    out = tmp_path / os.fsdecode(b"out-\xff\xfe")
    with RunOutput(out, expected=("x.txt",)) as run:
        run.path("x.txt").write_text("x")
        run.commit()
    assert (out / "x.txt").read_text() == "x" and not (out / LOCK_NAME).exists()


def test_commit_removes_an_expected_file_not_produced(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "figure.png").write_text("old figure")
    with RunOutput(out, expected=("data.csv", "figure.png")) as run:
        run.path("data.csv").write_text("new")
        run.commit()
    assert sorted(p.name for p in out.iterdir()) == ["data.csv"]


# ------------------------------------------------------------------ the lock

def test_a_second_run_into_the_same_out_is_refused(tmp_path):
    out = tmp_path / "out"
    with RunOutput(out) as held:
        _usage_error(["sim", "--duration", "0.16", "--out", out], r"in use.*pid")
        _usage_error([*CAMPAIGN, "--out", out], r"in use.*pid")
        assert sorted(p.name for p in out.iterdir()) == [LOCK_NAME]
        held.commit()
    assert not (out / LOCK_NAME).exists()


def test_two_campaign_processes_into_one_out(tmp_path):
    """Two real processes: the second is refused while the first holds --out."""
    out = tmp_path / "out"
    code = ("import sys, time; from quadmpc_tools.outputs import RunOutput\n"
            f"r = RunOutput({str(out)!r}).open(); print('held', flush=True)\n"
            "sys.stdin.readline(); r.abort()\n")
    holder = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        second = subprocess.run([sys.executable, "-m", "quadmpc_tools.cli", *CAMPAIGN,
                                 "--out", str(out)], capture_output=True, text=True)
        assert second.returncode == 2, second.stderr
        assert f"pid {holder.pid}" in second.stderr and "Traceback" not in second.stderr
        assert not (out / "records.jsonl").exists()
    finally:
        holder.communicate("\n", timeout=60)


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_a_stale_lock_is_taken_over_and_said(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    pid = _dead_pid()
    (out / LOCK_NAME).write_text(json.dumps({"pid": pid, "host": socket.gethostname()}))
    result = _invoke(["sim", "--duration", "0.16", "--out", out])
    assert result.exit_code == 0, result.output
    assert re.search(rf"stale lock.*pid {pid}", result.output), result.output
    assert (out / "summary.json").is_file() and not (out / LOCK_NAME).exists()


@pytest.mark.parametrize("holder, match", [
    ({"pid": 1, "host": "another-host.example"}, r"another-host\.example"),
    ("live", r"pid \d+ on this host, which is running"),
])
def test_a_lock_this_host_cannot_call_stale_is_refused(tmp_path, holder, match):
    out = tmp_path / "out"
    out.mkdir()
    if holder == "live":
        holder = {"pid": os.getppid(), "host": socket.gethostname()}
    (out / LOCK_NAME).write_text(json.dumps(holder))
    _usage_error(["sim", "--duration", "0.16", "--out", out], match)
    assert sorted(p.name for p in out.iterdir()) == [LOCK_NAME]


# ------------------------------------------------------------------ honest completion

def test_long_lookahead_without_capture_is_not_completed(tmp_path):
    out = tmp_path / "o"
    result = _invoke(["sim", "--radius", "5", "--lookahead", "100", "--duration", "20",
                      "--out", out])
    assert result.exit_code == 0, result.output
    s = json.loads((out / "summary.json").read_text())
    assert s["capture_time_s"] is None and s["path_completed"] is False


def _hairpin(tmp_path, out_m: float, gap_m: float) -> Path:
    f = tmp_path / f"hairpin_{out_m:g}_{gap_m:g}.csv"
    f.write_text(f"x,y,z\n0,0,2\n{out_m},0,2\n{out_m},{gap_m},2\n0,{gap_m},2\n")
    return f


def test_the_measured_hairpin_is_not_completed(tmp_path):
    out = tmp_path / "o"
    result = _invoke(["sim", "--path", "waypoints", "--waypoints", _hairpin(tmp_path, 30, 0.3),
                      "--out", out])
    assert result.exit_code == 0, result.output
    s = json.loads((out / "summary.json").read_text())
    assert s["path_completed"] is False, s
    assert s["arc_covered_fraction"] < 0.5


@settings(max_examples=6, deadline=None, derandomize=True)
@given(out_m=st.floats(20, 60), gap_m=st.floats(0.1, 1.0))
def test_hairpins_are_not_completed_by_a_short_cut(out_m, gap_m):
    """Start beside the first point and next to the last leg: however short the flight, it
    is completed only if the arc was flown."""
    from firmware_sim.closed_loop import fly_path
    from firmware_sim.scenarios import report_vehicle
    from quadmpc.paths import Polyline

    poly = Polyline([(0, 0, 2), (out_m, 0, 2), (out_m, gap_m, 2), (0, gap_m, 2)])
    flight = fly_path(poly, report_vehicle(), (0.0, 2.0, 2.0), duration=4.0)
    s = flight.summary
    flown = s["arc_flown_after_capture_m"] or 0.0
    assert not s["path_completed"] or flown >= 0.9 * poly.length - 2 * 5.0, s


def test_completion_needs_the_arc_covered():
    """Guidance progress past a lap without the track covering the circle is not a lap."""
    from firmware_sim import closed_loop as cl
    from quadmpc.paths import Circle

    circle = Circle((0, 0, 2), 10)
    n = 50
    rows = np.zeros((n, len(cl.COLUMNS)))
    rows[:, 0] = np.arange(n) * 0.08
    rows[:, 1:4] = (10.0, 0.0, 2.0)                   # hovering at one point of the circle
    flight = cl.Flight(rows, 0.08, ["SOLVED"] * n, [0] * n,
                       list(np.linspace(0, 2 * circle.length, n)))
    done, flown, share = cl.completion(flight, 0, None, None, circle, 0.5)
    assert not done and flown == 0.0 and share < 0.1
    theta = np.linspace(0, 2 * np.pi, n)
    rows[:, 1], rows[:, 2] = 10 * np.cos(theta), 10 * np.sin(theta)
    done, flown, share = cl.completion(flight, 0, None, None, circle, 0.5)
    assert done and share == 1.0 and flown == pytest.approx(circle.length, rel=0.01)
    assert not cl.completion(flight, None, None, None, circle, 0.5)[0]     # never captured


def test_every_status_is_in_the_experiments_table():
    """A max-iter drop: MAX_ITER and INVALID_INPUT steps are counted where INFEASIBLE is."""
    from quadmpc_tools.experiments import table

    s = {"capture_time_s": None, "cross_track_rms_m": None, "cross_track_max_m": None,
         "path_completed": False, "thrust_limit_violations": 0, "rate_limit_violations": 0,
         "body_rate_rms": 0.1, "solver_status_counts": {"SOLVED": 0, "INFEASIBLE": 0,
                                                        "MAX_ITER": 25, "INVALID_INPUT": 3}}
    text = table({"line_mi": s})
    head, _, row = text.splitlines()
    assert "max-iter" in head and "invalid input" in head
    assert "| 0 / 0 / 25 / 3 |" in row


def test_the_campaign_table_counts_max_iter_and_invalid_input():
    from firmware_sim.campaign.report import TABLE_HEAD

    assert "infeasible" in TABLE_HEAD[0] and "MAX_ITER" in TABLE_HEAD[0]
    assert "INVALID_INPUT" in TABLE_HEAD[0]


# ------------------------------------------------------------------ campaign options

def _vehicle(tmp_path, **override) -> Path:
    f = tmp_path / ("v_" + "_".join(f"{k}{v:g}" for k, v in override.items()) + ".json")
    f.write_text(json.dumps(dict(GOOD_VEHICLE, **override)))
    return f


@pytest.mark.parametrize("override", [{"omega_max": 1e300}, {"v_max_xy": 5e38}],
                         ids=["omega_max-1e300", "v_max_xy-5e38"])
def test_campaign_refuses_the_vehicles_sim_refuses(tmp_path, override):
    v = _vehicle(tmp_path, **override)
    out = tmp_path / "out"
    field = next(iter(override))
    _usage_error(["sim", "--vehicle", v, "--out", out], rf"--vehicle.*{field}.*float32")
    _usage_error([*CAMPAIGN, "--vehicle", v, "--out", out], rf"--vehicle.*{field}.*float32")
    assert not out.exists()


@SETTINGS
@given(field=st.sampled_from(["omega_max", "v_max_xy", "v_max_z"]),
       value=st.floats(3.5e38, 1e308))
def test_campaign_and_sim_refuse_float32_overflow_alike(tmp_path_factory, field, value):
    base = tmp_path_factory.mktemp("veh")
    v = _vehicle(base, **{field: value})
    out = base / "out"
    for argv in (["sim"], CAMPAIGN):
        _usage_error([*argv, "--vehicle", v, "--out", out], r"--vehicle.*float(32|64)")
    assert not out.exists()


@pytest.mark.parametrize("lookahead", ["0.1", "0.2", "1e5"])
def test_campaign_refuses_the_lookahead_sim_refuses(tmp_path, lookahead):
    out = tmp_path / "out"
    _usage_error(["sim", "--lookahead", lookahead, "--out", out], r"--lookahead")
    _usage_error([*CAMPAIGN, "--lookahead", lookahead, "--out", out], r"--lookahead")
    assert not out.exists()


@pytest.mark.parametrize("address", ["not a url", "http://host:8786", "tcp://host:0",
                                     "tcp://host:99999", "tcp://:8786", "host", ""])
def test_campaign_refuses_a_bad_scheduler_address(tmp_path, address):
    out = tmp_path / "out"
    _usage_error([*CAMPAIGN[:-3], "--quiet", "--scheduler", address, "--out", out],
                 r"--scheduler")
    assert not out.exists()


@SETTINGS
@given(text=st.text(min_size=0, max_size=40))
def test_scheduler_address_is_a_usage_error_or_an_address(text):
    import click

    from quadmpc_tools.campaign_cmd import scheduler_address

    try:
        assert scheduler_address(text) == text
    except click.BadParameter as exc:
        assert "--scheduler" in str(exc.param_hint)
    else:
        assert text == "local" or re.fullmatch(r"([a-z]+://)?\S+:\d+", text)


@given(requested=st.integers(1, 10**30), flights=st.integers(1, 10**6))
@settings(max_examples=50, deadline=None, derandomize=True)
def test_workers_are_clamped_to_the_flights_and_the_cores(requested, flights):
    from quadmpc_tools.campaign_cmd import WORKERS_PER_CORE, worker_count

    n = worker_count(requested, flights)
    assert 1 <= n <= min(flights, (os.cpu_count() or 1) * WORKERS_PER_CORE)
    assert n == min(requested, flights, (os.cpu_count() or 1) * WORKERS_PER_CORE)


def test_campaign_workers_100000_is_clamped_and_said(tmp_path):
    out = tmp_path / "out"
    result = _invoke(["campaign", "--flights", "2", "--duration", "0.16", "--workers",
                      "100000", "--quiet", "--out", out])
    assert result.exit_code == 0, result.output
    assert re.search(r"--workers 100000 clamped to [12]\b", result.output), result.output


@pytest.fixture(scope="module")
def campaign_records(tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign") / "out"
    result = CliRunner().invoke(main, [*CAMPAIGN, "--out", str(out)])
    assert result.exit_code == 0, result.output
    return out, (out / "records.jsonl").read_text()


@pytest.mark.parametrize("line, match", [
    ("{}", r"integer 'index'"),
    ('{"index": -1}', r"index -1 is outside"),
    ('{"index": true}', r"integer 'index'"),
    ('{"index": 1.5}', r"integer 'index'"),
    ("[1, 2]", r"JSON object"),
    ('"text"', r"JSON object"),
    ('{"float": "x"}', r"integer 'index'"),
    ('{"index": 0}', r"not a flight record"),
    ("not json", r"not a JSON record"),
    ("dup", r"recorded already \(line 2\)"),
], ids=["empty", "negative", "bool", "float", "array", "string", "float-object",
        "only-index", "not-json", "duplicate"])
def test_resume_checks_each_record_line(tmp_path, campaign_records, line, match):
    src, text = campaign_records
    out = tmp_path / "out"
    out.mkdir()
    lines = text.splitlines()
    extra = lines[1] if line == "dup" else line
    (out / "records.jsonl").write_text("\n".join([*lines, extra]) + "\n")
    before = (out / "records.jsonl").read_bytes()
    k = len(lines) + 1
    _usage_error([*CAMPAIGN, "--resume", "--out", out],
                 rf"--resume: .*records\.jsonl, line {k}: .*{match}")
    assert (out / "records.jsonl").read_bytes() == before


json_values = st.recursive(st.none() | st.booleans() | st.integers() | st.floats(
    allow_nan=False, allow_infinity=False) | st.text(max_size=5),
    lambda c: st.lists(c, max_size=3) | st.dictionaries(st.text(max_size=6), c, max_size=4),
    max_leaves=10)


@SETTINGS
@given(value=json_values | st.fixed_dictionaries({"index": st.integers(-5, 2**70)}))
def test_resume_record_lines_are_records_or_a_named_error(tmp_path_factory, campaign_records,
                                                          value):
    from firmware_sim import campaign as cp
    from firmware_sim.campaign import checkpoint

    _, text = campaign_records
    head = json.loads(text.splitlines()[0])
    f = tmp_path_factory.mktemp("rec") / "records.jsonl"
    f.write_text(text.splitlines()[0] + "\n" + json.dumps(value) + "\n")
    settings_ = cp.Settings(**{**head["settings"], "airframes": tuple(head["settings"]
                                                                       ["airframes"])})
    with pytest.raises(ValueError, match=rf"records\.jsonl, line 2: "):
        checkpoint.load(f, settings_, head["controller"])


# ------------------------------------------------------------------ bench

@SETTINGS
@given(seed=st.one_of(st.integers(max_value=-1), st.integers(min_value=2**32)))
def test_bench_seed_out_of_range_is_a_usage_error_leaving_nothing(tmp_path_factory, seed):
    base = tmp_path_factory.mktemp("bench")
    out = base / "out"
    result = _invoke(["bench", "--out", out, "--seed", seed, "--quick"])
    assert result.exit_code == 2 and "--seed" in result.output, result.output
    assert not out.exists() and list(base.iterdir()) == []


def test_bench_seed_minus_one(tmp_path):
    """The measured case: a usage error, and no out/build."""
    result = _invoke(["bench", "--out", tmp_path / "out", "--seed", "-1"])
    assert result.exit_code == 2 and re.search(r"--seed must be in 0\.\.", result.output)
    assert not (tmp_path / "out").exists()


def test_bench_run_writes_through_the_transaction(tmp_path, monkeypatch):
    """bench.run stages the results and the builds and moves them in together; a failure
    leaves no out/build."""
    from quadmpc import ArgumentError
    from quadmpc_tools.bench import run as bench_run

    monkeypatch.setattr(bench_run.harness, "missing_sources", lambda: [])
    monkeypatch.setattr(bench_run.bi, "check_reference_cost", lambda: None)

    def measure(out_dir, *args):
        assert out_dir.parent == tmp_path and (tmp_path / "out" / LOCK_NAME).is_file()
        (out_dir / "build").mkdir()
        (out_dir / "build" / "harness").write_text("exe")
        (out_dir / "bench.json").write_text("{}")
        return {}
    monkeypatch.setattr(bench_run, "_measure", measure)
    bench_run.run(tmp_path / "out", n_problems=10, seed=0)
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["bench.json", "build"]

    def broken(out_dir, *args):
        (out_dir / "build").mkdir()
        raise KeyboardInterrupt
    monkeypatch.setattr(bench_run, "_measure", broken)
    with pytest.raises(KeyboardInterrupt):
        bench_run.run(tmp_path / "new", n_problems=10, seed=0)
    assert not (tmp_path / "new").exists()
    _no_staging_left(tmp_path)
    with pytest.raises(ArgumentError, match="seed"):
        bench_run.run(tmp_path / "neg", seed=-1)
    assert not (tmp_path / "neg").exists()
