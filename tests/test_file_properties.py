"""Hypothesis at the file boundary: generated vehicle JSON and waypoint CSV files.

For any bytes, any JSON document and any CSV text, the loaders either return a valid object
or raise ValueError naming the file, never any other exception; well-formed files round-trip
exactly; and a generated file given to `quadmpc sim` either flies or is a usage error (exit
status 2, one message, no traceback). Derandomized, so CI is reproducible.
"""
from __future__ import annotations

import json
import math
import re
import string
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from quadmpc import Vehicle
from quadmpc import paths as qp
from quadmpc_tools.cli import main

SETTINGS = settings(max_examples=300, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])
FIELDS = ("f_min", "f_max", "omega_max", "g", "v_max_xy", "v_max_z", "horizontal_share",
          "p_min", "p_max", "name", "description")


def _write(data: bytes | str, suffix: str) -> Path:
    f = tempfile.NamedTemporaryFile("wb", suffix=suffix, delete=False)
    f.write(data.encode("utf-8", "surrogatepass") if isinstance(data, str) else data)
    f.close()
    return Path(f.name)


def _load_vehicle(data) -> Vehicle | None:
    path = _write(data, ".json")
    try:
        return Vehicle.from_json(path)
    except ValueError as exc:
        assert str(path) in str(exc), f"message does not name the file: {exc}"
        assert "\n" not in str(exc).strip() or "JSON" in str(exc)
        return None
    finally:
        path.unlink()


def _load_csv(data) -> qp.Polyline | None:
    path = _write(data, ".csv")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return qp.load_waypoints_csv(path)
    except ValueError as exc:
        assert str(path) in str(exc), f"message does not name the file: {exc}"
        return None
    finally:
        path.unlink()


# ------------------------------------------------------------------ vehicle JSON

numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                    st.integers(min_value=-10**30, max_value=10**30),
                    st.floats(min_value=-100, max_value=100))
json_values = st.recursive(
    st.one_of(st.none(), st.booleans(), numbers, st.text(max_size=8)),
    lambda inner: st.one_of(st.lists(inner, max_size=4),
                            st.dictionaries(st.text(max_size=6), inner, max_size=4)),
    max_leaves=12)
vehicle_like = st.dictionaries(st.one_of(st.sampled_from(FIELDS), st.text(max_size=8)),
                               json_values, max_size=12)


@SETTINGS
@given(st.binary(max_size=300))
def test_vehicle_any_bytes(data):
    _load_vehicle(data)


@SETTINGS
@given(vehicle_like)
def test_vehicle_any_json_object(d):
    v = _load_vehicle(json.dumps(d, allow_nan=True))
    if v is not None:                   # accepted: complete, finite, usable in both precisions
        for key in Vehicle.FILE_REQUIRED:
            assert key in d
        for key in ("f_min", "f_max", "omega_max", "g", "v_max_xy", "v_max_z"):
            assert math.isfinite(getattr(v, key))
        v.axis_limits_for("float64")


@SETTINGS
@given(st.text(alphabet=string.printable + "\ufeff\u00e9", max_size=200))
def test_vehicle_any_text(text):
    _load_vehicle(text)


valid_vehicles = st.fixed_dictionaries({
    "f_min": st.floats(0.5, 9.0), "f_max": st.floats(10.5, 40.0),
    "omega_max": st.floats(1.0, 60.0), "v_max_xy": st.floats(0.5, 15.0),
    "v_max_z": st.floats(0.5, 8.0)},
    optional={"g": st.just(9.81), "horizontal_share": st.floats(0.1, 0.9),
              "name": st.text(max_size=10),
              "p_min": st.lists(st.one_of(st.none(), st.floats(-1e3, -1.0)), min_size=3,
                                max_size=3),
              "p_max": st.lists(st.one_of(st.none(), st.floats(1.0, 1e3)), min_size=3,
                                max_size=3)})


@SETTINGS
@given(valid_vehicles, st.integers(0, 4))
def test_valid_vehicle_files_round_trip(d, indent):
    v = _load_vehicle(json.dumps(d, indent=indent))
    assert v is not None
    want = Vehicle.from_dict({k: val for k, val in d.items() if k != "name"})
    assert v == want
    assert Vehicle.from_dict(v.to_dict()) == v


# ------------------------------------------------------------------ waypoint CSV

cells = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                  st.integers(-10**7, 10**7).map(str), st.text(max_size=6),
                  st.sampled_from(["", " ", "1_0", "0x1", "1e999", "nan", "١", "\x00", '"']))


@SETTINGS
@given(st.lists(st.lists(cells, max_size=5), max_size=8),
       st.sampled_from(["x,y,z", "X,Y,Z", "z,x,y,t", "x,y", "x,x,y,z", "\ufeffx,y,z", ""]))
def test_csv_any_cells(rows, header):
    text = header + "\n" + "\n".join(",".join(r) for r in rows) + "\n"
    poly = _load_csv(text)
    if poly is not None:
        assert np.all(np.isfinite(poly.points)) and len(poly.points) >= 2
        assert np.all(np.abs(poly.points) <= qp.MAX_COORD)


@SETTINGS
@given(st.binary(max_size=300))
def test_csv_any_bytes(data):
    _load_csv(data)


points = st.lists(st.tuples(*[st.floats(-1e4, 1e4, allow_nan=False)] * 3), min_size=2,
                  max_size=30)


@SETTINGS
@given(points, st.permutations(["x", "y", "z", "t"]), st.booleans(), st.booleans())
def test_valid_csv_round_trips(pts, order, spaces, upper):
    pts = [tuple(float(np.float64(c)) for c in p) for p in pts]
    distinct = [p for i, p in enumerate(pts) if i == 0 or p != pts[i - 1]]
    total = sum(np.linalg.norm(np.subtract(b, a)) for a, b in zip(distinct, distinct[1:]))
    sep = " , " if spaces else ","
    head = sep.join(c.upper() if upper else c for c in order)
    lines = [head] + [sep.join(repr(p["xyz".index(c)]) if c in "xyz" else "7" for c in order)
                      for p in pts]
    poly = _load_csv("\n".join(lines) + "\n")
    if len(distinct) < 2 or total < qp.MIN_SIZE:
        assert poly is None
        return
    assert poly is not None
    np.testing.assert_array_equal(poly.points, np.array(distinct))
    assert poly.dropped_duplicates == len(pts) - len(distinct)


# ------------------------------------------------------------------ through the CLI

@settings(max_examples=12, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(st.one_of(st.lists(st.tuples(*[st.floats(-2e4, 2e4)] * 3), min_size=0, max_size=6)
                 .map(lambda ps: "x,y,z\n" + "".join(f"{a!r},{b!r},{c!r}\n" for a, b, c in ps)),
                 st.text(alphabet=string.printable, max_size=60)),
       st.one_of(valid_vehicles.map(json.dumps), vehicle_like.map(json.dumps)))
def test_generated_files_through_sim(csv_text, vehicle_text):
    with tempfile.TemporaryDirectory() as d:
        wp, vf = Path(d) / "wp.csv", Path(d) / "v.json"
        wp.write_text(csv_text)
        vf.write_text(vehicle_text)
        out = Path(d) / "out"
        result = CliRunner().invoke(main, ["sim", "--path", "waypoints", "--waypoints", str(wp),
                                           "--vehicle", str(vf), "--duration", "0.24",
                                           "--out", str(out)])
        crashed = result.exception is not None and not isinstance(result.exception, SystemExit)
        assert not crashed, f"{type(result.exception).__name__}: {result.exception}"
        assert "Traceback" not in result.output
        assert result.exit_code in (0, 1, 2), result.output
        if result.exit_code == 2:
            assert not out.exists()
            assert re.search(r"Invalid value for '--(waypoints|vehicle|path|airframe)'",
                             result.output), result.output
        else:
            summary = json.loads((out / "summary.json").read_text())
            assert summary["steps"] >= 0
