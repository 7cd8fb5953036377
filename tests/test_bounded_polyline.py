"""Bounded polylines (qmpc_<p>_path_prepare; docs/guidance.md, "Bounded polylines").

Oracle 1, the unprepared guidance: on every polyline whose windows hold fewer segments than
the bound, a prepared path gives the unprepared answers bit for bit (VTP, nearest point,
progress, mode, jump, and the whole guidance state), over random open/closed 3-D polylines
with repeated points, in both precisions.
Oracle 2, instruction counts (callgrind, deterministic): one update on 10^6 points costs
within 2x of one on a short path of the same spacing, and the dense worst case (the window
bound binding in every search) stays under the bound the docs state.
Then the table as caller-owned state: every disagreement a step reads is refused by name with
the guidance state untouched, prepare writes nothing on an error, and the Controller
prepares its polylines (deepcopy included).
"""
from __future__ import annotations

import copy
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from quadmpc import Controller, Vehicle
from quadmpc import paths as qp
from quadmpc._native import ffi, lib
from quadmpc.status import Error

from c_guidance import DTYPE, TAG, CGuidance

ROOT = Path(__file__).resolve().parent.parent
PRECISIONS = tuple(TAG)
#: the worst update the docs state for the default bound (x86 -O2 instructions, callgrind)
WORST_UPDATE_INSTRUCTIONS = 120_000


def random_polyline(rng, precision: str):
    n = int(rng.integers(2, 60))
    steps = rng.normal(size=(n, 3)) * rng.uniform(0.2, 3.0)
    steps[:, 2] *= rng.uniform(0.0, 0.5)
    pts = np.cumsum(steps, axis=0)
    for _ in range(int(rng.integers(0, 4))):       # repeated points (zero-length segments)
        i = int(rng.integers(0, n))
        pts = np.insert(pts, i, pts[i], axis=0)
    return pts.astype(DTYPE[precision]).astype(float), bool(rng.integers(0, 2))


@pytest.mark.parametrize("precision", PRECISIONS)
def test_prepared_answers_are_the_unprepared_ones(precision):
    rng = np.random.default_rng(11)
    flights = 0
    for case in range(40):
        pts, closed = random_polyline(rng, precision)
        plain = CGuidance((pts, closed), precision)
        prep = CGuidance((pts, closed), precision, prepared=True)
        if plain.fn("path_check")(plain.path) != Error.OK:
            assert prep.prepare_rc == plain.fn("path_check")(plain.path), case
            continue
        assert prep.prepare_rc == Error.OK, (case, Error(prep.prepare_rc).name)
        pos = pts[0] + rng.normal(size=3) * 0.5
        L = float(rng.uniform(0.5, 4.0))
        assert plain.init(pos) == prep.init(pos) == Error.OK
        assert bytes(ffi.buffer(plain.g)) == bytes(ffi.buffer(prep.g)), case
        for k in range(80):
            a, b = plain.update_raw(pos, L), prep.update_raw(pos, L)
            assert a == b, (case, k)
            assert a[0] == Error.OK, (case, k, Error(a[0]).name)
            vtp = np.array(list(plain.out.vtp))
            pos = pos + 0.3 * (vtp - pos) + rng.normal(size=3) * 0.05
        flights += 1
    assert flights >= 30


# ---- instruction counts -----------------------------------------------------------------

#: built once per run: with pytest-xdist the tests using them share a worker (conftest.py)
BUILT_ONCE = ("guidance_window",)   # the guidance-window harness


@pytest.fixture(scope="module")
def guidance_window(tmp_path_factory):
    """firmware/sil/guidance_window.c built for the host (the program the target traces)."""
    if shutil.which("valgrind") is None or shutil.which("gcc") is None:
        pytest.skip("valgrind and gcc are needed for instruction counts")
    # gcc -O2 -g -std=c99 -ffp-contract=off (-g changes no instruction): the drop's objects
    # are the benchmark's own at those flags (its object cache), compiled once
    from quadmpc_tools.bench import harness as bench_harness

    work = tmp_path_factory.mktemp("poly")
    exe = work / "guidance_window"
    sil = ROOT / "firmware" / "sil"
    own = (sil / "guidance_window.c", sil / "platform_host.c")
    drop_objs, objs = bench_harness.compile_objects(work, "-O2", own,
                                                    extra_headers=[sil / "replay_platform.h"])
    subprocess.run(["gcc", "-O2", *drop_objs, *(str(objs[s]) for s in own), "-lm", "-o",
                    str(exe)], check=True)
    return exe


def update_instructions(exe: Path, prec: str, count: int, spacing: float, wiggle: float,
                        L: float, updates: int = 40, prepared: int = 1) -> tuple[int, str]:
    """Instructions per guidance update (inside qmpc_<p>_guidance_update only) and the run's
    checksum line."""
    tag = f"{prec}.{count}.{spacing}.{prepared}"
    out, params = exe.parent / f"cg.{tag}", exe.parent / f"params.{tag}"
    params.write_text(f"{count} {spacing} {wiggle} {L} {updates} {prepared} {prec}\n")
    run = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                          f"--toggle-collect=qmpc_{prec}_guidance_update", str(exe),
                          str(params)], capture_output=True, text=True, check=True)
    total = next(int(line.split()[1]) for line in out.read_text().splitlines()
                 if line.startswith(("summary:", "totals:")))
    return total // updates, run.stdout.strip()


@pytest.mark.parametrize("prec, small, spacing, wiggle, L", [
    ("f64", 10, 1.0, 0.2, 1.0),           # 9 m against 10^6 m
    # float32 stops at |x| <= 1e4 m and 65,536 m of path: 10^6 points need ~1 cm spacing, and
    # 10 points at 1 cm are shorter than the window, so 1,000 points (10 m) stand in
    ("f32", 1000, 0.01, 0.004, 0.25),
])
def test_update_cost_does_not_grow_with_point_count(guidance_window, prec, small, spacing, wiggle,
                                                    L):
    """20 updates from the start: both paths are flown mid-path (no end in sight)."""
    few, few_line = update_instructions(guidance_window, prec, small, spacing, wiggle, L, 20)
    many, many_line = update_instructions(guidance_window, prec, 1_000_000, spacing, wiggle, L, 20)
    print(f"\n{prec}: {small} points {few:,} instructions per update, 10^6 points {many:,} "
          f"({many / few:.2f}x)")
    assert "error 0" in few_line and "error 0" in many_line
    assert many <= 2 * few


def test_dense_worst_case_is_bounded_and_still_advances(guidance_window):
    """0.5 mm spacing, L = 0.25 m: the exit lies 500 segments ahead, past the bound of 256, so
    every search stops at the bound; progress still advances and the VTP stays within L."""
    for prec in ("f32", "f64"):
        ir, line = update_instructions(guidance_window, prec, 1_000_000, 0.0005, 0.0002, 0.25)
        progress = float(re.search(r"progress (\S+)", line).group(1))
        print(f"\n{prec} dense: {ir:,} instructions per update; {line}")
        assert "error 0" in line
        assert ir <= WORST_UPDATE_INSTRUCTIONS
        assert progress > 1.0            # 40 updates of 0.3 x the VTP distance (about 4 cm)


def test_dense_path_vtp_is_ahead_and_inside_the_sphere():
    """Where the bound binds, the VTP is the end of the last segment searched: ahead of the
    projection, nearer than L (the unprepared guidance would find the crossing at L)."""
    n, spacing, L = 4000, 0.0005, 0.25
    pts = np.stack([np.arange(n) * spacing, np.zeros(n), np.full(n, 2.0)], axis=1)
    prep = CGuidance((pts, False), "float64", prepared=True)
    plain = CGuidance((pts, False), "float64")
    pos = np.array([0.2, 0.0, 2.0])
    assert prep.init(pos) == plain.init(pos) == Error.OK
    rc, _, _ = prep.update_raw(pos, L)
    assert rc == Error.OK
    vtp = np.array(list(prep.out.vtp))
    assert 0.0 < vtp[0] - pos[0] < L
    assert vtp[0] - pos[0] >= 0.9 * 256 * spacing - 1e-9     # a whole bound's worth ahead
    rc, _, _ = plain.update_raw(pos, L)
    assert rc == Error.OK and abs(plain.out.vtp[0] - pos[0] - L) < 1e-9


# ---- the table is caller-owned state --------------------------------------------------------

def line_points(n=200, spacing=1.0):
    return np.stack([np.arange(n) * spacing, (np.arange(n) % 2) * 0.3, np.full(n, 2.0)], axis=1)


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("corrupt, error", [
    ("point", Error.PATH_ARC),            # a point moved after prepare
    ("point_nan", Error.PATH_NONFINITE),
    ("point_far", Error.PATH_RANGE),
    ("arc_nan", Error.PATH_ARC),
    ("arc_shift", Error.PATH_ARC),        # an entry no longer the sum of the lengths
])
def test_a_table_that_disagrees_is_refused_where_read(precision, corrupt, error):
    g = CGuidance((line_points(), False), precision, prepared=True)
    assert g.prepare_rc == Error.OK
    pos = np.array([0.0, 0.0, 2.0])
    assert g.init(pos) == Error.OK
    for _ in range(5):
        rc, _, _ = g.update_raw(pos, 2.0)
        assert rc == Error.OK
        pos = pos + np.array([0.5, 0.0, 0.0])
    i = 6                                 # a segment inside the next window
    if corrupt == "point":
        g.pts[i][1] = g.pts[i][1] + 0.25
    elif corrupt == "point_nan":
        g.pts[i][0] = float("nan")
    elif corrupt == "point_far":
        g.pts[i][0] = 1e12 if precision == "float64" else 1e9
    elif corrupt == "arc_nan":
        g.arc[i] = float("nan")
    else:
        g.arc[i] = g.arc[i] + 0.5
    state = bytes(ffi.buffer(g.g))
    rc, _, after = g.update_raw(pos, 2.0)
    assert rc == error, Error(rc).name
    assert after == state                 # refused: the progress is untouched
    # far from the damage the table is not read, and the path still flies
    far = CGuidance((line_points(), False), precision, prepared=True)
    far.pts[150][1] = far.pts[150][1] + 0.25
    assert far.init(np.array([0.0, 0.0, 2.0])) == Error.PATH_ARC   # init reads every segment


@pytest.mark.parametrize("precision", PRECISIONS)
def test_prepare_refuses_by_name_and_writes_nothing(precision):
    t = f"qmpc_{TAG[precision]}_"
    prepare, check = getattr(lib, t + "path_prepare"), getattr(lib, t + "path_check")
    g = CGuidance((line_points(20), False), precision)
    arc = ffi.new(f"{t}real[21]")
    assert prepare(g.path, arc, 19) == Error.PATH_ARC        # too short a table
    assert g.path.arc == ffi.NULL
    assert prepare(g.path, ffi.NULL, 21) == Error.NULL
    assert prepare(ffi.NULL, arc, 21) == Error.NULL
    circle = ffi.new(f"{t}path_t *", {"kind": qp.KIND_CIRCLE, "radius": 1.0})
    assert prepare(circle, arc, 21) == Error.PATH_KIND
    g.pts[3][0] = float("nan")
    assert prepare(g.path, arc, 21) == Error.PATH_NONFINITE
    assert g.path.arc == ffi.NULL
    g.pts[3][0] = 3.0
    assert prepare(g.path, arc, 21) == Error.OK and g.path.arc == arc
    assert check(g.path) == Error.OK
    arc[0] = 0.5                                               # the table's ends: O(1) check
    assert check(g.path) == Error.PATH_ARC
    arc[0] = 0.0
    arc[19] = float("inf")                                    # the total (19 segments)
    assert check(g.path) == Error.PATH_ARC
    # a run of repeated points longer than the bound allows: refused when prepared only
    limit = 16
    pts = np.concatenate([line_points(5), np.repeat(line_points(5)[-1:], limit + 1, axis=0),
                          line_points(5) + [10.0, 0, 0]])
    rep = CGuidance((pts, False), precision, prepared=True)
    assert rep.prepare_rc == Error.PATH_REPEATS
    assert rep.fn("path_check")(rep.path) == Error.OK          # unprepared: accepted as before
    ok = CGuidance((np.delete(pts, 5, axis=0), False), precision, prepared=True)  # 16 repeats
    assert ok.prepare_rc == Error.OK


def test_controller_prepares_its_polylines_and_deepcopy_keeps_its_own_table():
    n = 1_000_000          # 0.99 m apart: the far end plus L stays inside float64's 1e6 m
    pts = np.stack([np.arange(n) * 0.99, (np.arange(n) % 2) * 0.2, np.full(n, 2.0)], axis=1)
    ctrl = Controller(Vehicle(), qp.Polyline(pts), precision="float64")
    structs = ctrl.c_structs()
    assert structs["path"].arc != ffi.NULL
    assert structs["path"].arc[n - 1] == pytest.approx(np.linalg.norm(np.diff(pts, axis=0),
                                                                      axis=1).sum(), rel=1e-8)
    p, v, a, R = np.array([0.0, 0.1, 2.0]), np.zeros(3), np.zeros(3), np.eye(3)
    first = ctrl.step(p, v, a, R)
    twin = copy.deepcopy(ctrl)
    assert twin.c_structs()["path"].arc != structs["path"].arc
    structs["path"].arc[0] = 1.0          # damage the original's table: the copy flies on
    refused = ctrl.step(p, v, a, R)
    assert refused.error == Error.PATH_ARC and refused.status.name == "INVALID_INPUT"
    assert twin.step(p, v, a, R).error == Error.OK
    assert first.error == Error.OK
