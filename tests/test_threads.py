"""Controller across threads, against single-thread results (docs/reliability.md).

* One Controller per thread: every thread flies its own sequence; each command equals,
  bit for bit, the one a single-threaded controller gives for the same sequence.
* One Controller shared by all threads: every thread steps it with the same inputs, so the
  k-th step (in whatever order the lock admits them) must give the k-th command of a
  single-threaded run; the multiset of commands must equal the single-threaded sequence.
  Before the lock, the reused C buffers raced (thrust 0.0 with SOLVED; 901 of 12,000
  commands wrong).
* ``copy.copy`` is refused; ``copy.deepcopy`` is independent and in the same state.
No wall-clock assertion anywhere: only results are compared.
"""
from __future__ import annotations

import copy
import sys
import threading

import numpy as np
import pytest

from quadmpc import Controller, Status
from quadmpc import paths as qp

from firmware_sim.scenarios import report_vehicle

CIRCLE = qp.Circle((0.0, 0.0, 2.0), 20.0)
START = (15.0, 0.0, 2.0)
THREADS = 6


def _key(cmd) -> bytes:
    """Every number of a command, as bytes (bit-exact comparison)."""
    parts = [np.float64(cmd.thrust), cmd.body_rates, cmd.jerk, cmd.acc_cmd, cmd.target,
             np.float64(cmd.cross_track), np.float64(cmd.progress), cmd.initial,
             cmd.axis_target, cmd.limits]
    return b"".join(np.ascontiguousarray(p, dtype=np.float64).tobytes() for p in parts) + \
        bytes([int(cmd.status), int(cmd.guidance_mode)]) + int(cmd.health).to_bytes(4, "little")


def _inputs(seed: int, n: int):
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        ang = 0.02 * k + 0.3 * seed
        p = np.array([15.0 * np.cos(ang), 15.0 * np.sin(ang), 2.0]) + rng.normal(0, 0.05, 3)
        v = np.array([-np.sin(ang), np.cos(ang), 0.0]) * 2.0 + rng.normal(0, 0.05, 3)
        a = rng.normal(0, 0.2, 3)
        out.append((p, v, a, np.eye(3)))
    return out


def _controller(precision: str) -> Controller:
    return Controller(report_vehicle(), CIRCLE, L=5.0, precision=precision,
                      initial_position=START)


def _run_threads(target, args_list):
    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)            # switch threads as often as possible
    errors = []

    def wrap(*args):
        try:
            target(*args)
        except BaseException as exc:      # noqa: BLE001 - reported below
            errors.append(exc)
    try:
        threads = [threading.Thread(target=wrap, args=a) for a in args_list]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(old)
    assert not errors, errors


@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_one_controller_per_thread_matches_single_thread(precision):
    n = 300
    seqs = [_inputs(seed, n) for seed in range(THREADS)]
    expected = []
    for seq in seqs:
        ctrl = _controller(precision)
        expected.append([_key(ctrl.step(*x)) for x in seq])
    got = [None] * THREADS

    def fly(i):
        ctrl = _controller(precision)
        got[i] = [_key(ctrl.step(*x)) for x in seqs[i]]

    _run_threads(fly, [(i,) for i in range(THREADS)])
    for i in range(THREADS):
        assert got[i] == expected[i], f"thread {i} differs from its single-thread run"


@pytest.mark.parametrize("precision", ["float32", "float64"])
@pytest.mark.parametrize("mode", ["path", "target"])
def test_shared_controller_is_serialised(precision, mode):
    n = 150
    x = _inputs(7, 1)[0]
    kw = {"target": (3.0, 4.0, 2.5)} if mode == "target" else {}
    single = _controller(precision)
    expected = sorted(_key(single.step(*x, **kw)) for _ in range(n * THREADS))
    shared = _controller(precision)
    got: list[list] = [[] for _ in range(THREADS)]

    def fly(i):
        for _ in range(n):
            cmd = shared.step(*x, **kw)
            assert not (cmd.status == Status.SOLVED and cmd.thrust == 0.0), "torn command"
            got[i].append(_key(cmd))

    _run_threads(fly, [(i,) for i in range(THREADS)])
    assert sorted(k for g in got for k in g) == expected
    # and the controller ends in the state of the single-threaded one
    assert _key(shared.step(*x, **kw)) == _key(single.step(*x, **kw))


def test_shared_controller_reset_and_memory_are_serialised():
    """reset(), reset_memory(), memory and load_memory interleaved with steps never raise
    or return a torn command."""
    ctrl = _controller("float32")
    seq = _inputs(3, 200)

    def stepper():
        for x in seq:
            cmd = ctrl.step(*x)
            assert np.isfinite(cmd.thrust) and cmd.thrust > 0

    def fiddler():
        for k in range(200):
            if k % 3 == 0:
                ctrl.reset(START)
            m = ctrl.memory
            ctrl.load_memory(m)
            if k % 5 == 0:
                ctrl.reset_memory()

    _run_threads(lambda f: f(), [(stepper,), (stepper,), (fiddler,)])


def test_copy_is_refused_and_deepcopy_is_independent():
    ctrl = _controller("float32")
    seq = _inputs(1, 40)
    for x in seq[:10]:
        ctrl.step(*x)
    with pytest.raises(TypeError, match="deepcopy"):
        copy.copy(ctrl)
    twin = copy.deepcopy(ctrl)
    assert twin._guidance != ctrl._guidance and twin._memory != ctrl._memory
    assert bytes(twin._ffi.buffer(twin._guidance)) == bytes(ctrl._ffi.buffer(ctrl._guidance))
    a = [_key(ctrl.step(*x)) for x in seq[10:]]
    b = [_key(twin.step(*x)) for x in seq[10:]]
    assert a == b                          # same state, same answers
    # stepping one does not move the other
    before = bytes(twin._ffi.buffer(twin._guidance))
    ctrl.step(*seq[0])
    assert bytes(twin._ffi.buffer(twin._guidance)) == before


def test_deepcopy_of_a_polyline_controller_owns_its_points():
    poly = qp.Polyline([(0, 0, 2), (20, 0, 2), (20, 20, 2)])
    ctrl = Controller(report_vehicle(), poly, L=3.0, initial_position=(0, 1, 2))
    twin = copy.deepcopy(ctrl)
    assert twin._path.points != ctrl._path.points
    del ctrl
    import gc
    gc.collect()
    cmd = twin.step((1, 1, 2), (0, 0, 0), (0, 0, 0), np.eye(3))
    assert np.isfinite(cmd.thrust) and cmd.error.name == "OK"
