"""Binary files exchanged with the C harnesses in firmware/bench/ (little-endian throughout).
Each layout is also written out in the header comment of the harness that reads or writes it;
keep both in sync.

Problems (``write_problems`` / ``read_problems``; read by bench_axis.c)::

    offset  size  field
    0       8     magic  b"QMPCPRB1"
    8       4     uint32 count M
    12      4     uint32 fields per record F (= 10)
    16      8*F*M float64 records, row-major, one per problem:
                  p0, v0, a0, target, p_min, p_max, v_max, a_min, a_max, j_max

    Unbounded position limits are stored as IEEE +-inf. The float32 instances cast each field.

Axis solutions (bench_axis.c ``--solutions``; ``read_solutions``), per selected instance in
``--instances`` order: M*N float64 jerk (row-major, float32 widened), M int32 status,
M int32 iterations.

Axis timings (bench_axis.c ``--timings``; ``read_timings``), per selected instance: M float64
single-shot latencies of the first timed pass [ns], then M float64 per-problem minima [ns].

Flights (``write_flights``; read by bench_flight.c): the inputs of every flight-step call of
recorded closed-loop flights::

    8 bytes magic b"QMPCFLT6", uint32 flight count F, uint32 0; then per flight:
    int32   kind, clockwise, count, closed, steps, 0
    float64 origin[3], direction[3], length, radius, amplitude, wavelength, corner_tolerance
    float64 points[count][3]                                   (polyline vertices)
    float64 axis limits[3][6] (p_min, p_max, v_max, a_min, a_max, j_max), then the 23
            scalars FLIGHT_CONFIG_FIELDS (the SIL record's order; yaw_mode as a float64)
    float64 initial position[3]                                (guidance_init)
    float64 state[steps][18]: p[3], v[3], a[3], R[3][3] row-major (what the controller saw)

Flight outputs (bench_flight.c ``--outputs``; ``read_flight_outputs``), per selected instance:
S records of len(FLIGHT_OUT_FIELDS) float64 (S = all steps of all flights, in file order).
Flight timings (``--timings``; ``read_timings``): as the axis timings, per step.
"""
from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

from quadmpc_tools.firmware.sil_words import CONFIG_FIELDS
from quadmpc.arguments import read_bounded

PROBLEMS_MAGIC = b"QMPCPRB1"
PROBLEM_FIELDS = ("p0", "v0", "a0", "target", "p_min", "p_max", "v_max", "a_min", "a_max",
                  "j_max")
_PROBLEMS_HEADER = struct.Struct("<8sII")

FLIGHTS_MAGIC = b"QMPCFLT6"
#: scalar fields of qmpc_<p>_flight_config_t in the order bench_flight.c reads them
FLIGHT_CONFIG_FIELDS = CONFIG_FIELDS
#: one record of bench_flight.c --outputs: the command of one step (iterations: sum over the
#: three axes; error: qmpc_error_t; health: QMPC_HEALTH_* bits)
FLIGHT_OUT_FIELDS = ("thrust", "w1", "w2", "w3", "jx", "jy", "jz", "vtp_x", "vtp_y", "vtp_z",
                     "status", "iterations", "error", "health")
OUT = {name: i for i, name in enumerate(FLIGHT_OUT_FIELDS)}


# ---------------------------------------------------------------------------- problems
def write_problems(path: str | Path, problems) -> Path:
    """Write a ProblemSet (or anything with ``records()``) as a problem file."""
    path = Path(path)
    rec = problems.records().astype("<f8", copy=False)
    if rec.ndim != 2 or rec.shape[1] != len(PROBLEM_FIELDS):
        raise ValueError(f"problem records must be (M, {len(PROBLEM_FIELDS)}), got {rec.shape}")
    with open(path, "wb") as fh:
        fh.write(_PROBLEMS_HEADER.pack(PROBLEMS_MAGIC, rec.shape[0], len(PROBLEM_FIELDS)))
        fh.write(rec.tobytes(order="C"))
    return path


def read_problems(path: str | Path) -> np.ndarray:
    """Read a problem file back as an (M, 10) float64 array."""
    data = read_bounded(path)
    magic, m, f = _PROBLEMS_HEADER.unpack_from(data, 0)
    if magic != PROBLEMS_MAGIC or f != len(PROBLEM_FIELDS):
        raise ValueError(f"{path}: not a quadmpc problem file (magic {magic!r}, fields {f})")
    rec = np.frombuffer(data, dtype="<f8", offset=_PROBLEMS_HEADER.size)
    if rec.size != m * f:
        raise ValueError(f"{path}: expected {m * f} values, found {rec.size}")
    return rec.reshape(m, f).astype(np.float64)


# ---------------------------------------------------------------------------- harness outputs
def read_solutions(path: Path, m: int, n: int, count: int) -> list:
    """bench_axis --solutions: per instance (jerk (m, n), status (m,), iterations (m,))."""
    raw = read_bounded(path)
    expected = count * (8 * m * n + 8 * m)
    if len(raw) != expected:
        raise ValueError(f"{path}: {len(raw)} bytes, expected {expected} ({count} instances, "
                         f"{m} problems, horizon {n})")
    out, off = [], 0
    for _ in range(count):
        jerk = np.frombuffer(raw, dtype="<f8", count=m * n, offset=off).reshape(m, n).copy()
        off += 8 * m * n
        status = np.frombuffer(raw, dtype="<i4", count=m, offset=off).astype(int)
        off += 4 * m
        iters = np.frombuffer(raw, dtype="<i4", count=m, offset=off).astype(int)
        off += 4 * m
        out.append((jerk, status, iters))
    return out


def read_timings(path: Path, count: int, m: int) -> np.ndarray:
    """--timings of either harness: (count, 2, m) ns, [:, 0] first timed pass, [:, 1] minima."""
    return np.frombuffer(read_bounded(path), dtype="<f8").reshape(count, 2, m)


def read_flight_outputs(path: Path, count: int, steps: int | None = None) -> np.ndarray:
    """bench_flight --outputs: (count, steps, len(FLIGHT_OUT_FIELDS)) float64."""
    y = np.frombuffer(read_bounded(path), dtype="<f8")
    return y.reshape(count, -1 if steps is None else steps, len(FLIGHT_OUT_FIELDS)).copy()


# ---------------------------------------------------------------------------- flights
def write_flights(path: str | Path, records) -> Path:
    """The flight-step inputs of recorded flights (flights.FlightRecord) as a flight file."""
    path = Path(path)
    with open(path, "wb") as fh:
        fh.write(FLIGHTS_MAGIC + struct.pack("<II", len(records), 0))
        for r in records:
            f = r.spec.path.c_fields()
            pts = np.ascontiguousarray(np.asarray(f["points"], dtype="<f8").reshape(-1, 3))
            fh.write(struct.pack("<6i", int(f["kind"]), int(f["clockwise"]), int(f["count"]),
                                 int(f["closed"]), r.steps, 0))
            fh.write(np.array([*f["origin"], *f["direction"], f["length"], f["radius"],
                               f["amplitude"], f["wavelength"], f["corner_tolerance"]],
                              dtype="<f8").tobytes())
            fh.write(pts.tobytes())
            c = r.config
            fh.write(np.array([*np.ravel(c["axis_limits"]), *(c[k] for k in FLIGHT_CONFIG_FIELDS)],
                              dtype="<f8").tobytes())
            fh.write(np.array(r.initial_position, dtype="<f8").tobytes())
            fh.write(np.ascontiguousarray(np.column_stack([r.p, r.v, r.a, r.R.reshape(-1, 9)]),
                                          dtype="<f8").tobytes())
    return path


def recorded_outputs(records) -> np.ndarray:
    """(S, len(FLIGHT_OUT_FIELDS)): what Controller.step returned during the recorded
    flights, in the harness's output order."""
    return np.concatenate([np.column_stack([r.thrust, r.body_rates, r.jerk, r.vtp, r.status,
                                            r.axis_iterations.sum(axis=1), r.error, r.health])
                           for r in records]).astype(float)
