"""The CLI and file boundary (docs/reliability.md): a table of bad inputs, each with a clean
message or an honest result.

Rules asserted for every row of the table:

* a user error (bad option, file, JSON, path size for the precision, unwritable --out) exits
  with status 2, prints a message naming the option / file / row / field, never a traceback,
  and writes nothing (the --out directory does not appear);
* a run that starts but cannot complete exits with status 1 and a one-line reason, after
  writing its files, with summary.json marked ``partial`` (fault injection below);
* the runtime (Python API) raises ValueError naming the argument.

The cases of the classes in docs/reliability.md are in tests/test_bad_inputs.py and at the
end of this file; the table holds more than 60 others.
"""
from __future__ import annotations

import json
import math
import re
import types
import warnings

import numpy as np
import pytest
from click.testing import CliRunner

from quadmpc import Controller, Vehicle
from quadmpc import paths as qp
from quadmpc_tools.cli import main

from firmware_sim.scenarios import report_vehicle

GOOD_VEHICLE = {"f_min": 5.0, "f_max": 20.0, "omega_max": 20.0, "v_max_xy": 3.0,
                "v_max_z": 2.0}


def _vehicle_text(**override) -> str:
    d = dict(GOOD_VEHICLE, **override)
    return json.dumps({k: v for k, v in d.items() if v is not ...})


#: name -> file content (str: UTF-8 text, bytes: raw)
FILES = {
    "v_partial.json": '{"f_max": 25}',
    "v_string.json": _vehicle_text(f_min="5"),
    "v_dup.json": '{"f_min": 5, "f_min": 6, "f_max": 20, "omega_max": 20, "v_max_xy": 3, '
                  '"v_max_z": 2}',
    "v_deep.json": "[" * 100_000 + "]" * 100_000,
    "v_digits.json": '{"f_min": 5, "f_max": ' + "9" * 5000 + ', "omega_max": 20, '
                     '"v_max_xy": 3, "v_max_z": 2}',
    "v_empty.json": "",
    "v_bom.json": "\ufeff" + _vehicle_text(),
    "v_name_int.json": _vehicle_text(name=3),
    "v_misspelt.json": '{"f_min": 5, "fmax": 20}',
    "v_array.json": "[5, 20, 20, 3, 2]",
    "v_pmin_short.json": _vehicle_text(p_min=[0, 0]),
    "v_neg_share.json": _vehicle_text(horizontal_share=-0.5),
    "v_f32_overflow.json": _vehicle_text(omega_max=1e300),
    "v_big_g.json": _vehicle_text(g=1e30, f_max=2e30),
    "v_huge_file.json": '{"description": "' + "x" * (1 << 20) + '"}',
    "v_latin1.json": b'{"name": "caf\xe9", "f_min": 5}',
    "v_trailing.json": _vehicle_text() + " {}",
    "w_bom.csv": "\ufeffx,y,z\n0,0,2\n10,0,2\n",
    "w_underscore.csv": "x,y,z\n1_000,0,2\n0,0,2\n",
    "w_dup_header.csv": "x,y,z,x\n0,0,2,5\n10,0,2,6\n",
    "w_big_cell.csv": "x,y,z\n1,2," + "3" * 140_000 + "\n4,5,6\n",
    "w_nul.csv": "x,y,z\n0,0,2\n1,\x00,2\n",
    "w_quote.csv": 'x,y,z\n0,0,2\n"1,2,3\n',
    "w_unicode_digit.csv": "x,y,z\n\u0661,0,2\n0,0,2\n",
    "w_hex.csv": "x,y,z\n0x10,0,2\n0,0,2\n",
    "w_whitespace.csv": "x,y,z\n   \n\t\n",
    "w_f32_far.csv": "x,y,z\n0,0,2\n20000,0,2\n",
    "w_f32_long.csv": "x,y,z\n" + "".join(f"{(-1) ** i * 9000},{i},2\n" for i in range(6)),
    "w_too_many.csv": "x,y,z\n" + "".join(f"{i % 7},{i % 11},2\n"
                                           for i in range(qp.MAX_POINTS + 2)),
    "w_only_header.csv": "X,Y,Z\n",
    "w_semicolon.csv": "x;y;z\n0;0;2\n1;1;2\n",
    "w_exp_overflow.csv": "x,y,z\n1e400,0,2\n0,0,2\n",
    "w_missing_col.csv": "x,y,z\n0,0\n1,1,2\n",
    "w_latin1.csv": b"x,y,z\n0,0,2\n1\xe9,0,2\n",
    "w_ok.csv": "x,y,z\n0,0,2\n20,0,2\n20,20,2\n",
    "not_a_drop/README": "",
}


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("boundary")
    out = {}
    for name, content in FILES.items():
        p = d / name
        p.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            p.write_bytes(content)
        else:
            p.write_text(content, encoding="utf-8")
        out[name.split(".")[0].split("/")[0]] = str(p)
    out["not_a_drop"] = str(d / "not_a_drop")
    out["a_file"] = out["w_ok"]
    out["long"] = str(d / ("n" * 300))
    out["dir"] = str(d)
    return out


#: (id, argv, exit status, regex the output must match); {name} is a file of FILES
CLI_CASES = [
    # ---- sim: options
    ("sim-duration-too-long", ["sim", "--duration", "4000"], 2, r"--duration.*at most|3600"),
    ("sim-duration-underscore", ["sim", "--duration", "1_0"], 2, r"--duration.*not a number"),
    ("sim-duration-hex", ["sim", "--duration", "0x10"], 2, r"--duration.*not a number"),
    ("sim-duration-below-step", ["sim", "--duration", "0.01"], 2, r"--duration.*control step"),
    ("sim-radius-f32-beyond", ["sim", "--radius", "2e4"], 2, r"--radius.*float32.*float64"),
    ("sim-radius-f32-tiny", ["sim", "--radius", "0.1"], 2, r"--radius.*float32"),
    ("sim-radius-f64-beyond", ["sim", "--radius", "2e6", "--precision", "float64"], 2,
     r"--radius"),
    ("sim-lookahead-f32-tiny", ["sim", "--lookahead", "0.1"], 2, r"--lookahead.*0\.25"),
    ("sim-lookahead-f32-huge", ["sim", "--lookahead", "2e4"], 2, r"--lookahead"),
    ("sim-lookahead-text", ["sim", "--lookahead", "five"], 2, r"--lookahead.*not a number"),
    ("sim-wind-storm", ["sim", "--wind", "51"], 2, r"--wind.*\[0, 50\]"),
    ("sim-wind-mean-big", ["sim", "--wind-mean", "60", "0", "0"], 2, r"--wind-mean"),
    ("sim-wind-mean-nan", ["sim", "--wind-mean", "nan", "0", "0"], 2, r"--wind-mean.*finite"),
    ("sim-wind-mean-two", ["sim", "--wind-mean", "1", "2"], 2, r"--wind-mean"),
    ("sim-thrust-scale-zero", ["sim", "--thrust-scale", "0"], 2, r"--thrust-scale"),
    ("sim-thrust-scale-negative", ["sim", "--thrust-scale", "-1"], 2, r"--thrust-scale"),
    ("sim-thrust-scale-no-hover", ["sim", "--thrust-scale", "0.4"], 2,
     r"--thrust-scale.*9\.81"),
    ("sim-thrust-scale-inf", ["sim", "--thrust-scale", "inf"], 2, r"--thrust-scale.*finite"),
    ("sim-rate-lag-negative", ["sim", "--rate-lag", "-0.1"], 2, r"--rate-lag"),
    ("sim-rate-lag-long", ["sim", "--rate-lag", "2"], 2, r"--rate-lag.*\[0, 1\]"),
    ("sim-rate-lag-nan", ["sim", "--rate-lag", "nan"], 2, r"--rate-lag.*finite"),
    ("sim-drag-negative", ["sim", "--drag", "-1"], 2, r"--drag"),
    ("sim-drag-huge", ["sim", "--drag", "11"], 2, r"--drag"),
    ("sim-seed-too-big", ["sim", "--seed", str(2**32)], 2, r"--seed"),
    ("sim-seed-float", ["sim", "--seed", "1.5"], 2, r"--seed"),
    ("sim-airframe-unknown", ["sim", "--airframe", "jet"], 2, r"--airframe"),
    ("sim-yaw-mode-unknown", ["sim", "--yaw-mode", "spin"], 2, r"--yaw-mode"),
    ("sim-cost-unknown", ["sim", "--cost", "fancy"], 2, r"--cost"),
    ("sim-noise-with-value", ["sim", "--noise=yes"], 2, r"noise"),
    ("sim-instance-missing", ["sim", "--instance", "{dir}/nope"], 2, r"--instance"),
    ("sim-instance-not-a-drop", ["sim", "--instance", "{not_a_drop}"], 2, r"--instance"),
    ("sim-instance-not-a-drop-with-cost", ["sim", "--instance", "{not_a_drop}", "--cost",
                                           "report"], 2, r"--instance.*model\.json"),
    ("sim-waypoints-wrong-path", ["sim", "--waypoints", "{w_ok}"], 2,
     r"--waypoints.*--path waypoints"),
    ("sim-unknown-command", ["fly"], 2, r"No such command"),
    # ---- sim: vehicle files
    ("vehicle-partial", ["sim", "--vehicle", "{v_partial}"], 2, r"--vehicle.*missing field"),
    ("vehicle-string-number", ["sim", "--vehicle", "{v_string}"], 2, r"f_min must be a real"),
    ("vehicle-duplicate-key", ["sim", "--vehicle", "{v_dup}"], 2, r"duplicate key 'f_min'"),
    ("vehicle-deep-nesting", ["sim", "--vehicle", "{v_deep}"], 2, r"v_deep\.json.*nested"),
    ("vehicle-5000-digits", ["sim", "--vehicle", "{v_digits}"], 2,
     r"v_digits\.json.*f_max must be finite"),
    ("vehicle-empty-file", ["sim", "--vehicle", "{v_empty}"], 2, r"v_empty\.json.*not valid"),
    ("vehicle-name-not-string", ["sim", "--vehicle", "{v_name_int}"], 2, r"'name' must be"),
    ("vehicle-misspelt-key", ["sim", "--vehicle", "{v_misspelt}"], 2, r"unknown.*fmax"),
    ("vehicle-array", ["sim", "--vehicle", "{v_array}"], 2, r"mapping"),
    ("vehicle-p_min-short", ["sim", "--vehicle", "{v_pmin_short}"], 2, r"p_min"),
    ("vehicle-negative-share", ["sim", "--vehicle", "{v_neg_share}"], 2, r"horizontal_share"),
    ("vehicle-float32-overflow", ["sim", "--vehicle", "{v_f32_overflow}"], 2,
     r"omega_max.*float32"),
    ("vehicle-huge-g", ["sim", "--vehicle", "{v_big_g}"], 2, r"--vehicle.*float32"),
    ("vehicle-file-too-big", ["sim", "--vehicle", "{v_huge_file}"], 2, r"bytes"),
    ("vehicle-not-utf8", ["sim", "--vehicle", "{v_latin1}"], 2, r"v_latin1\.json.*UTF-8"),
    ("vehicle-trailing-data", ["sim", "--vehicle", "{v_trailing}"], 2, r"not valid JSON"),
    ("vehicle-is-a-directory", ["sim", "--vehicle", "{dir}"], 2, r"--vehicle.*directory"),
    # ---- sim: waypoint files
    ("csv-underscore", ["sim", "--path", "waypoints", "--waypoints", "{w_underscore}"], 2,
     r"row 2.*'x' is not a number: '1_000'"),
    ("csv-duplicate-header", ["sim", "--path", "waypoints", "--waypoints", "{w_dup_header}"],
     2, r"row 1.*x appear more than once"),
    ("csv-cell-too-big", ["sim", "--path", "waypoints", "--waypoints", "{w_big_cell}"], 2,
     r"w_big_cell\.csv: row 2.*field limit"),
    ("csv-nul-byte", ["sim", "--path", "waypoints", "--waypoints", "{w_nul}"], 2,
     r"w_nul\.csv: row 3"),
    ("csv-open-quote", ["sim", "--path", "waypoints", "--waypoints", "{w_quote}"], 2,
     r"w_quote\.csv"),
    ("csv-unicode-digit", ["sim", "--path", "waypoints", "--waypoints", "{w_unicode_digit}"],
     2, r"row 2.*not a number"),
    ("csv-hex", ["sim", "--path", "waypoints", "--waypoints", "{w_hex}"], 2,
     r"row 2.*not a number"),
    ("csv-whitespace-rows", ["sim", "--path", "waypoints", "--waypoints", "{w_whitespace}"], 2,
     r"fewer than 2"),
    ("csv-float32-far", ["sim", "--path", "waypoints", "--waypoints", "{w_f32_far}"], 2,
     r"--waypoints.*points\[1\].*float32"),
    ("csv-float32-too-long", ["sim", "--path", "waypoints", "--waypoints", "{w_f32_long}"], 2,
     r"--waypoints.*total length.*float32"),
    ("csv-too-many-rows", ["sim", "--path", "waypoints", "--waypoints", "{w_too_many}"], 2,
     rf"more than {qp.MAX_POINTS} waypoints"),
    ("csv-header-only-uppercase", ["sim", "--path", "waypoints", "--waypoints",
                                   "{w_only_header}"], 2, r"fewer than 2"),
    ("csv-semicolons", ["sim", "--path", "waypoints", "--waypoints", "{w_semicolon}"], 2,
     r"header lacks"),
    ("csv-exponent-overflow", ["sim", "--path", "waypoints", "--waypoints",
                               "{w_exp_overflow}"], 2, r"row 2.*not finite"),
    ("csv-missing-column-value", ["sim", "--path", "waypoints", "--waypoints",
                                  "{w_missing_col}"], 2, r"row 2.*missing value.*'z'"),
    ("csv-not-utf8", ["sim", "--path", "waypoints", "--waypoints", "{w_latin1}"], 2,
     r"w_latin1\.csv.*UTF-8"),
    # ---- sim: --out
    ("out-under-a-file", ["sim", "--out", "{a_file}/sub"], 2, r"--out.*is a file"),
    ("out-under-proc", ["sim", "--out", "/proc/quadmpc-out"], 2, r"--out"),
    ("out-name-too-long", ["sim", "--out", "{long}"], 2, r"--out.*longer"),
    ("out-is-a-file", ["sim", "--out", "{a_file}"], 2, r"--out"),
    # ---- campaign (checked before any worker starts; --out not created)
    ("campaign-flights-huge", ["campaign", "--flights", "99999999999"], 2, r"--flights"),
    ("campaign-flights-float", ["campaign", "--flights", "1e12"], 2, r"--flights"),
    ("campaign-duration-below-a-step", ["campaign", "--duration", "1e-9"], 2, r"--duration"),
    ("campaign-duration-inf", ["campaign", "--duration", "inf"], 2, r"--duration"),
    ("campaign-duration-too-long", ["campaign", "--duration", "4000"], 2, r"--duration"),
    ("campaign-seed-negative", ["campaign", "--seed", "-1"], 2, r"--seed"),
    ("campaign-lookahead-nan", ["campaign", "--lookahead", "nan"], 2, r"--lookahead"),
    ("campaign-capture-negative", ["campaign", "--capture", "-1"], 2, r"--capture"),
    ("campaign-out-under-a-file", ["campaign", "--out", "{a_file}/x"], 2, r"--out.*is a file"),
    ("campaign-vehicle-bad", ["campaign", "--vehicle", "{a_file}"], 2, r"--vehicle"),
    # ---- experiments
    ("experiments-duration-below-1", ["experiments", "--duration", "0.5"], 2, r"--duration"),
    ("experiments-duration-too-long", ["experiments", "--duration", "4000"], 2,
     r"--duration"),
    ("experiments-duration-nan", ["experiments", "--duration", "nan"], 2, r"--duration"),
    ("experiments-seed-huge", ["experiments", "--seed", str(2**40)], 2, r"--seed"),
    ("experiments-out-under-a-file", ["experiments", "--out", "{a_file}/x"], 2, r"--out"),
    ("experiments-instance-not-a-drop", ["experiments", "--instance", "{not_a_drop}"], 2,
     r"--instance"),
    # ---- codegen
    ("codegen-horizon-zero", ["codegen", "--name", "m", "--horizon", "0", "--dt", "0.1"], 2,
     r"horizon"),
    ("codegen-horizon-text", ["codegen", "--name", "m", "--horizon", "x", "--dt", "0.1"], 2,
     r"--horizon"),
    ("codegen-dt-nan", ["codegen", "--name", "m", "--horizon", "5", "--dt", "nan"], 2,
     r"--dt.*finite"),
    ("codegen-dt-negative", ["codegen", "--name", "m", "--horizon", "5", "--dt", "-0.1"], 2,
     r"--dt"),
    ("codegen-weight-negative", ["codegen", "--name", "m", "--horizon", "5", "--dt", "0.1",
                                 "--w-jerk", "-1"], 2, r"--w-jerk"),
    ("codegen-weight-inf", ["codegen", "--name", "m", "--horizon", "5", "--dt", "0.1",
                            "--w-position", "inf"], 2, r"--w-position.*finite"),
    ("codegen-name-not-identifier", ["codegen", "--name", "1abc", "--horizon", "5", "--dt",
                                     "0.1"], 2, r"name"),
    ("codegen-max-iter-zero", ["codegen", "--name", "m", "--horizon", "5", "--dt", "0.1",
                               "--max-iter", "0"], 2, r"--max-iter"),
    ("codegen-missing-options", ["codegen"], 2, r"missing --name, --horizon, --dt"),
    ("codegen-packaged-not-empty", ["codegen", "--packaged", "--out", "{dir}"], 2,
     r"not empty"),
    ("codegen-out-under-a-file", ["codegen", "--name", "m", "--horizon", "5", "--dt", "0.1",
                                  "--out", "{a_file}/drop"], 2, r"--out.*is a file"),
]


@pytest.mark.parametrize("argv, status, match", [c[1:] for c in CLI_CASES],
                         ids=[c[0] for c in CLI_CASES])
def test_cli_bad_input(tmp_path, files, argv, status, match):
    argv = [a.format(**files) for a in argv]
    out = tmp_path / "out"
    if argv[0] in ("sim", "experiments", "codegen", "campaign") and "--out" not in argv:
        argv += ["--out", str(out)]
    if argv[0] == "sim" and "--duration" not in argv:
        argv += ["--duration", "0.16"]
    result = CliRunner().invoke(main, argv)
    crashed = result.exception is not None and not isinstance(result.exception, SystemExit)
    assert not crashed, f"uncaught {type(result.exception).__name__}: {result.exception}"
    assert "Traceback" not in result.output
    assert result.exit_code == status, f"{argv}: exit {result.exit_code}\n{result.output}"
    assert re.search(match, result.output, re.IGNORECASE | re.DOTALL), result.output
    if status == 2:
        assert not out.exists(), f"a user error wrote {sorted(out.iterdir())}"
        errors = [line for line in result.output.splitlines() if line.startswith("Error")]
        assert len(errors) == 1, result.output


# ------------------------------------------------------------------ honest results

@pytest.mark.parametrize("argv", [
    ["sim", "--vehicle", "{v_bom}"],                              # a BOM is fine
    ["sim", "--path", "waypoints", "--waypoints", "{w_bom}"],
    ["sim", "--radius", "9995", "--precision", "float32"],        # the float32 maximum flies
                                                                  # (1e4 less L: the extent)
    ["sim", "--radius", "2e4", "--precision", "float64"],         # float64 takes more
], ids=["vehicle-bom", "csv-bom", "radius-f32-max", "radius-f64-2e4"])
def test_cli_unusual_but_valid(tmp_path, files, argv):
    argv = [a.format(**files) for a in argv] + ["--duration", "0.8", "--out",
                                                 str(tmp_path / "o")]
    result = CliRunner().invoke(main, argv)
    assert result.exit_code == 0, result.output
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["partial"] is False and s["invalid_steps"] == 0


# ------------------------------------------------------------------ runs that cannot complete

def _inject(monkeypatch, what: str, at: int = 5):
    """Fault injection into the simulated plant, from step ``at``."""
    from firmware_sim.quadrotor import Quadrotor

    real_measured, real_step = Quadrotor.measured_state, Quadrotor.step
    count = {"k": 0}

    def measured(self):
        p, v, a = real_measured(self)
        count["k"] += 1
        if count["k"] > at and what == "leave-range":
            p = p + np.array([3e4, 0.0, 0.0])             # beyond the float32 guidance
        return p, v, a

    if what == "overflow":
        # the flight step's answer to finite data it cannot represent (ERR_OVERFLOW): the safe
        # command, cross-track 0, VTP (0, 0, 0), progress held. Today's flight step clamps
        # every estimate the plant can produce, so the answer is injected here.
        from quadmpc import Status
        from quadmpc.controller import Controller as C
        from quadmpc.status import Error

        real_ctrl_step = C.step

        def ctrl_step(self, *args, **kwargs):
            cmd = real_ctrl_step(self, *args, **kwargs)
            if count["k"] > at:
                fields = {f: getattr(cmd, f) for f in cmd.FIELDS}
                fields.update(status=Status.INVALID_INPUT, error=Error.OVERFLOW,
                              cross_track=0.0, target=np.zeros(3))
                cmd = types.SimpleNamespace(**fields, thrust_clamped=cmd.thrust_clamped,
                                            rates_clamped=cmd.rates_clamped)
            return cmd
        monkeypatch.setattr(C, "step", ctrl_step)

    def step(self, thrust, rates, dt):
        real_step(self, thrust, rates, dt)
        if what == "diverge" and count["k"] > at:
            self.p = self.p * np.nan

    monkeypatch.setattr(Quadrotor, "measured_state", measured)
    monkeypatch.setattr(Quadrotor, "step", step)


@pytest.mark.parametrize("what, reason", [
    ("leave-range", r"refused the state at t = 0\.40 s.*POSITION"),
    ("diverge", r"plant diverged"),
    ("overflow", r"refused as INVALID_INPUT"),
])
def test_run_that_cannot_complete_writes_partial_results(tmp_path, monkeypatch, what, reason):
    _inject(monkeypatch, what)
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["sim", "--duration", "2", "--out", str(out)])
    assert result.exit_code == 1, result.output
    assert not isinstance(result.exception, Exception) or isinstance(result.exception,
                                                                     SystemExit)
    errors = [line for line in result.output.splitlines() if line.startswith("Error")]
    assert len(errors) == 1 and re.search(reason, errors[0]), result.output
    s = json.loads((out / "summary.json").read_text())
    rows = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1, ndmin=2)
    if what == "overflow":
        assert s["invalid_steps"] > 0 and s["partial"] is False
        assert s["invalid_step_errors"], s
    else:
        assert s["partial"] is True and re.search(reason, s["end_reason"])
        assert 0 < len(rows) == s["steps"] <= 7
    assert s["path_completed"] is False


def test_all_invalid_flight_is_never_tracked(monkeypatch):
    """Every step INVALID_INPUT (cross-track 0, VTP (0, 0, 0)) must not read as 'captured at
    0.00 s' with perfect tracking."""
    from firmware_sim.closed_loop import fly_path
    from firmware_sim.scenarios import report_path

    _inject(monkeypatch, "overflow", at=0)
    path, start = report_path("circle")
    flight = fly_path(path, report_vehicle(), start, duration=1.0)
    s = flight.summary
    assert s["invalid_steps"] == s["steps"] > 0
    assert s["capture_time_s"] is None and s["cross_track_rms_m"] is None
    assert s["cross_track_max_m"] is None and not s["path_completed"]
    assert not flight.valid.any()


def test_failed_write_leaves_the_old_outputs(tmp_path, monkeypatch):
    """Atomic outputs: a run that fails while writing leaves --out exactly as it was."""
    out = tmp_path / "out"
    assert CliRunner().invoke(main, ["sim", "--duration", "0.4", "--out", str(out)]).exit_code \
        == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    import quadmpc_tools.flight_files as ff

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(ff, "plot_flight", broken)
    result = CliRunner().invoke(main, ["sim", "--duration", "0.8", "--out", str(out)])
    assert result.exit_code == 1 and "No space left" in result.output
    assert "Traceback" not in result.output
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


# ------------------------------------------------------------------ Python API

API_CASES = [
    ("controller-f32-radius", lambda: Controller(report_vehicle(), qp.Circle((0, 0, 2), 2e4),
                                                 initial_position=(2e4 - 5, 0, 2)), "path"),
    ("controller-f32-L-small", lambda: Controller(report_vehicle(), qp.Circle((0, 0, 2), 20),
                                                  L=0.1, initial_position=(15, 0, 2)), "L"),
    ("controller-f32-start-far", lambda: Controller(report_vehicle(), qp.Circle((0, 0, 2), 20),
                                                    initial_position=(2e4, 0, 2)), "guidance"),
    ("polyline-too-many", lambda: qp.Polyline(np.zeros((qp.MAX_POINTS + 1, 3))), "at most"),
    ("polyline-too-long", lambda: qp.Polyline([(-9e5, 0, 0), (9e5, 0, 0)] * 60), "exceeds"),
    ("parse-underscore", lambda: qp.parse_number("1_000"), "not a number"),
    ("parse-empty", lambda: qp.parse_number(""), "not a number"),
    ("parse-unicode", lambda: qp.parse_number("\u0661"), "not a number"),
    ("limits-precision", lambda: qp.guidance_limits("float16"), "precision"),
    ("problem-precision", lambda: qp.guidance_problem(qp.Circle((0, 0, 0), 1), "half"),
     "precision"),
    ("vehicle-from-dict-unknown", lambda: Vehicle.from_dict({"thrust": 1}), "unknown"),
    ("fly-zero-steps", lambda: _fly_for(0.01), "duration"),
]


def _fly_for(duration):
    from firmware_sim.closed_loop import fly_path
    from firmware_sim.scenarios import report_path

    path, start = report_path("line")
    return fly_path(path, report_vehicle(), start, duration=duration)


@pytest.mark.parametrize("make, match", [c[1:] for c in API_CASES], ids=[c[0] for c in API_CASES])
def test_api_bad_input(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_table_size():
    """The table is a sweep, not a sample: at least 60 bad CLI/file/API inputs beyond the 15
    or so that reproduce the classes of docs/reliability.md."""
    assert len(CLI_CASES) + len(API_CASES) >= 60 + 15


# ------------------------------------------------------------------ strict JSON everywhere

def _strict(text: str):
    def no_constant(name):
        raise ValueError(f"non-standard JSON constant {name}")
    return json.loads(text, parse_constant=no_constant)


#: every command that writes JSON, each its own test (so xdist workers share them): sim (normal,
#: never captured, partial), experiments, codegen --packaged, campaign
JSON_RUNS = {
    "sim": ["sim", "--duration", "0.4"],
    "never": ["sim", "--duration", "0.4", "--radius", "500"],
    "exp": ["experiments", "--duration", "1"],
    "drop": ["codegen", "--packaged"],
    "camp": ["campaign", "--flights", "2", "--duration", "1", "--workers", "1", "--quiet"],
    "partial": ["sim", "--duration", "1"],
}


@pytest.mark.parametrize("name", JSON_RUNS)
def test_every_json_the_project_writes_is_strict(name, tmp_path, monkeypatch):
    """Each JSON file the command writes parses with a parser that refuses NaN/Infinity."""
    if name == "partial":
        _inject(monkeypatch, "leave-range")
    result = CliRunner().invoke(main, [*JSON_RUNS[name], "--out", str(tmp_path / name)])
    # 1 is an honest partial result (the injected fault must give one)
    assert result.exit_code in ((1,) if name == "partial" else (0, 1)), (name, result.output)
    written = sorted(tmp_path.rglob("*.json"))
    assert written, f"{name} wrote no JSON"
    for path in written:
        _strict(path.read_text())
    if name == "never":
        never = _strict((tmp_path / "never" / "summary.json").read_text())
        assert never["capture_time_s"] is None and never["cross_track_rms_m"] is None


def test_sample_vehicle_files_are_strict_json():
    import importlib.resources as ir

    data = ir.files("quadmpc_tools") / "data"
    for name in ("vehicle_agile.json", "vehicle_crazyflie.json"):
        _strict((data / name).read_text())


def test_outputs_dumps_is_strict():
    from quadmpc_tools.outputs import dumps

    text = dumps({"a": math.nan, "b": [math.inf, -math.inf, 1.5], "c": np.float32(np.nan),
                  "d": np.arange(3), "e": np.bool_(True)})
    assert _strict(text) == {"a": None, "b": [None, None, 1.5], "c": None, "d": [0, 1, 2],
                             "e": True}


# ------------------------------------------------------------------ sample vehicle files

@pytest.mark.parametrize("name", ["agile", "crazyflie"])
def test_sample_vehicle_files_match_the_airframes(name):
    import importlib.resources as ir

    from firmware_sim.scenarios import airframe

    with ir.as_file(ir.files("quadmpc_tools") / "data" / f"vehicle_{name}.json") as f:
        v = Vehicle.from_json(f)
    assert v == airframe(name)[0]
    for precision in ("float32", "float64"):
        v.axis_limits_for(precision)


def test_sample_vehicle_file_flies(tmp_path):
    import importlib.resources as ir

    with ir.as_file(ir.files("quadmpc_tools") / "data" / "vehicle_crazyflie.json") as f:
        result = CliRunner().invoke(main, ["sim", "--vehicle", str(f), "--airframe",
                                           "crazyflie", "--duration", "20", "--out",
                                           str(tmp_path)])
    assert result.exit_code == 0, result.output
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["capture_time_s"] is not None and s["invalid_steps"] == 0


def test_sim_help_documents_the_vehicle_schema():
    text = CliRunner().invoke(main, ["sim", "--help"]).output
    for word in ("Required: f_min, f_max", "omega_max", "v_max_xy", "v_max_z", "Optional: g",
                 "horizontal_share", "p_min", "null", "vehicle_agile.json",
                 "vehicle_crazyflie.json", "Exit status"):
        assert word in text, word


def test_vehicle_defaults_fly_the_packaged_drop():
    """Vehicle() is the report's airframe and flies the packaged N = 5 drop (the library's
    defaults must fly). A vehicle file must still be complete: it describes one
    airframe, and mixing in another's numbers for a forgotten field hides the mistake."""
    from firmware_sim.closed_loop import fly_path
    from firmware_sim.scenarios import AIRFRAMES, report_path

    assert Vehicle() == Vehicle(**AIRFRAMES["report"][0])
    path, start = report_path("circle")
    s = fly_path(path, Vehicle(), start, duration=20.0).summary
    assert s["capture_time_s"] is not None
    assert s["solver_status_counts"]["INFEASIBLE"] <= 0.02 * s["steps"]
    assert Vehicle.FILE_REQUIRED == ("f_min", "f_max", "omega_max", "v_max_xy", "v_max_z")


def test_parse_number_accepts_plain_decimals():
    for text, value in (("1", 1.0), ("-2.5", -2.5), ("+.5", 0.5), ("3.", 3.0), ("1e-3", 1e-3),
                        (" 7 ", 7.0), ("1E+2", 100.0)):
        assert qp.parse_number(text) == value
    assert math.isnan(qp.parse_number("nan")) and qp.parse_number("-inf") == -math.inf


def test_waypoint_warnings_reach_the_cli_as_a_note(tmp_path):
    f = tmp_path / "dup.csv"
    f.write_text("x,y,z\n0,0,2\n0,0,2\n20,0,2\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = CliRunner().invoke(main, ["sim", "--path", "waypoints", "--waypoints", str(f),
                                           "--duration", "0.4", "--out", str(tmp_path / "o")])
    assert result.exit_code == 0, result.output
    assert "dropped 1 duplicate" in result.output
