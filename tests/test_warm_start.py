"""Warm start (qmpc_<instance>_axis_solve_warm, AxisMPC.solve(..., warm=AxisWarmStart)).

The warm answer must be the cold one within the agreement tests' tolerances
(test_axis_reference.py: float64 cost 1e-6 relative to max(J, 1e-2) and violation 1e-7;
float32 1e-3 and 1e-4 relative), with the same status, on

* recorded closed-loop sequences: every axis of bench flights (quadmpc_tools.bench.flights,
  the closed loop the benchmark records), in order, one state per axis;
* random sequences: random walks of state and target, and unrelated random problems;
* corrupted and foreign states: random bytes, a valid tag with random, repeated or
  out-of-range ids, another instance's state, another problem's state. A state is a hint the
  solver verifies, never trusts.

Plus the deterministic proxies of what warm start is for: fewer active-set changes on the
closed-loop sequences, and an empty state giving exactly (bit for bit) the cold solve.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import quadmpc_tools.reference as ref
from quadmpc import AxisLimits, AxisMPC, Controller, Status
from quadmpc.axis import AxisWarmStart

PRECISIONS = ("float64", "float32")
COSTS = ("report", "smooth")
COST_FLOOR = 1e-2
TOL = {"float64": dict(viol=1e-7, relative=False, cost=1e-6),
       "float32": dict(viol=1e-4, relative=True, cost=1e-3)}
RHO = (1e2, 1e2, 1e3)      # phase-2 slack penalties per state kind (codegen/model.py)


def objective(r: ref.Reference, p: ref.Problem, jerk, status) -> float:
    """The cost the status says was minimised: the tracking cost, plus for INFEASIBLE the
    slack penalties on the largest violation of each state kind."""
    j = r.cost(p, jerk)
    if status == Status.INFEASIBLE:
        xs = r.simulate(p, jerk)
        p_min, p_max, v_max, a_min, a_max, _ = p.limits
        viol = (max(np.max(p_min - xs[:, 0]), np.max(xs[:, 0] - p_max), 0.0),
                max(np.max(np.abs(xs[:, 1]) - v_max), 0.0),
                max(np.max(a_min - xs[:, 2]), np.max(xs[:, 2] - a_max), 0.0))
        j += sum((rho * v) ** 2 for rho, v in zip(RHO, viol))
    return j


def check_same_answer(mpc, r, p: ref.Problem, cold, warm, precision):
    tol = TOL[precision]
    assert warm.status == cold.status, (p, cold, warm)
    assert np.all(np.isfinite(warm.jerk)) and np.all(np.abs(warm.jerk) <= np.float32(p.limits[5])
                                                     if precision == "float32"
                                                     else np.abs(warm.jerk) <= p.limits[5])
    if cold.status == Status.INVALID_INPUT:
        assert np.all(warm.jerk == 0)
        return 0.0
    if cold.status == Status.SOLVED:
        # the flights fly without a position box: +-inf bounds (ref.Reference takes finite)
        finite = ref.Problem(p.p0, p.v0, p.a0, p.target,
                             tuple(np.clip(p.limits, -1e30, 1e30)))
        assert r.violation(finite, warm.jerk, relative=tol["relative"]) <= tol["viol"], (p, warm)
    jc = objective(r, p, cold.jerk, cold.status)
    jw = objective(r, p, warm.jerk, warm.status)
    rel = (jw - jc) / max(jc, COST_FLOOR)
    assert rel <= tol["cost"], (p, cold, warm, jc, jw)
    return rel


def solve_sequence(mpc, problems, warm, precision, r):
    """Solve a sequence cold and warm; returns (worst rel. cost, cold changes, warm changes)."""
    worst, it_cold, it_warm = 0.0, 0, 0
    for p in problems:
        lim = AxisLimits(*p.limits)
        cold = mpc.solve(p.p0, p.v0, p.a0, p.target, lim)
        hot = mpc.solve(p.p0, p.v0, p.a0, p.target, lim, warm=warm)
        worst = max(worst, check_same_answer(mpc, r, p, cold, hot, precision))
        it_cold += cold.iterations
        it_warm += hot.iterations
    return worst, it_cold, it_warm


#: built once per run: with pytest-xdist the tests using them share a worker (conftest.py)
BUILT_ONCE = ("flight_sequences", "capped_instance")   # the recorded flights, the capped drop


# ------------------------------------------------------------------ recorded closed loops
@pytest.fixture(scope="module")
def flight_sequences():
    """Per recorded flight and axis, the sequence of problems the flight step solved."""
    from quadmpc_tools.bench import flights

    seqs = []
    for kind, variant in (("sine", 1), ("circle", 2), ("line", 1)):
        rec = flights.record_flight(flights.flight_spec(kind, variant, seed=3), duration=12.0)
        states, targets, limits, axis, _ = rec.axis_problems()
        for k in range(3):
            sel = np.flatnonzero(axis == k)
            seqs.append([ref.Problem(*states[i], targets[i], tuple(limits[i])) for i in sel])
    return seqs


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("cost", COSTS)
def test_warm_equals_cold_on_recorded_flights(flight_sequences, cost, precision):
    mpc = AxisMPC(precision, cost=cost)
    r = ref.Reference.of(mpc)
    worst, it_cold, it_warm = 0.0, 0, 0
    for seq in flight_sequences:
        w, c, h = solve_sequence(mpc, seq, mpc.warm_start(), precision, r)
        worst, it_cold, it_warm = max(worst, w), it_cold + c, it_warm + h
    n = sum(map(len, flight_sequences))
    print(f"{cost} {precision}: {n} closed-loop solves, worst rel. cost warm vs cold "
          f"{worst:.2e}; active-set changes per solve cold {it_cold / n:.2f}, "
          f"warm {it_warm / n:.2f}")
    # what warm start is for (deterministic proxy, not a time): far fewer changes
    assert it_warm <= 0.8 * it_cold, (it_warm, it_cold)


# ------------------------------------------------------------------ random sequences
def random_walk(rng, count: int):
    """A drifting problem: state and target move a little each step, boxes fixed."""
    base = ref.random_problems(rng, 1)[0]
    p0, v0, a0, target = base.p0, base.v0, base.a0, base.target
    lim = base.limits
    out = []
    for _ in range(count):
        p0 += rng.normal(0, 0.05)
        v0 = float(np.clip(v0 + rng.normal(0, 0.1), -1.05 * lim[2], 1.05 * lim[2]))
        a0 = float(np.clip(a0 + rng.normal(0, 0.3), lim[3] * 1.05, lim[4] * 1.05))
        target += rng.normal(0, 0.3)
        out.append(ref.Problem(p0, v0, a0, target, lim))
    return out


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("cost", COSTS)
def test_warm_equals_cold_on_random_sequences(cost, precision):
    mpc = AxisMPC(precision, cost=cost)
    r = ref.Reference.of(mpc)
    rng = np.random.default_rng(20261216 + COSTS.index(cost))
    worst = 0.0
    for _ in range(40):                                  # random walks
        w, _, _ = solve_sequence(mpc, random_walk(rng, 25), mpc.warm_start(), precision, r)
        worst = max(worst, w)
    w, _, _ = solve_sequence(mpc, ref.random_problems(rng, 1000), mpc.warm_start(), precision, r)
    print(f"{cost} {precision}: worst rel. cost warm vs cold {max(worst, w):.2e}")


# ------------------------------------------------------------------ corrupted states
def corrupted_states(mpc: AxisMPC, rng, problems):
    """Warm states a caller could hand in by mistake: (label, bytes). Layout of
    qmpc_<p>_axis_warm_t: uint32 tag, int8 phase, uint8 n_active, int16 active[N + 3], pad."""
    size = len(mpc.warm_start().to_bytes())
    n_max = mpc.horizon + 3
    m = 8 * mpc.horizon                                   # 2 ids per row, 4 N rows
    other = AxisMPC(mpc.precision, cost="smooth" if mpc.cost == "report" else "report")
    good, foreign = mpc.warm_start(), other.warm_start()
    for p in problems:                                    # states that hold a set
        lim = AxisLimits(*p.limits)
        if not good.active:
            mpc.solve(p.p0, p.v0, p.a0, p.target, lim, warm=good)
        if not foreign.active:
            other.solve(p.p0, p.v0, p.a0, p.target, lim, warm=foreign)
    assert good.active and foreign.active
    tag = good.to_bytes()[:4]

    def state(phase, ids, count=None):
        ids = np.asarray(ids, dtype="<i2")
        raw = tag + bytes([phase % 256, (len(ids) if count is None else count) % 256])
        return (raw + np.resize(ids, n_max).tobytes()).ljust(size, b"\0")

    out = [("another problem's state", good.to_bytes()),
           ("another instance's state", foreign.to_bytes())]
    for _ in range(30):
        k = int(rng.integers(1, n_max + 1))
        out.append(("random bytes", rng.bytes(size)))
        out.append(("tag + random ids", state(rng.integers(1, 3), rng.integers(-40, m + 40, k))))
        out.append(("tag + one id repeated", state(1, np.full(k, rng.integers(0, m)))))
        out.append(("tag + distinct valid ids", state(rng.integers(1, 3),
                                                      rng.permutation(m)[:k])))
        out.append(("tag + too many ids", state(1, rng.permutation(m)[:n_max],
                                                count=int(rng.integers(n_max + 1, 256)))))
        out.append(("tag + bad phase", state(int(rng.choice([0, 3, 127, 255])),
                                             rng.permutation(m)[:k])))
    assert all(len(b) == size for _, b in out)
    return out


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("cost", COSTS)
def test_corrupted_states_are_never_trusted(cost, precision):
    mpc = AxisMPC(precision, cost=cost)
    r = ref.Reference.of(mpc)
    rng = np.random.default_rng(99 + COSTS.index(cost))
    problems = ref.random_problems(rng, 150)
    states = corrupted_states(mpc, rng, problems)
    warm = mpc.warm_start()
    worst, used = 0.0, 0
    for i, p in enumerate(problems):
        lim = AxisLimits(*p.limits)
        cold = mpc.solve(p.p0, p.v0, p.a0, p.target, lim)
        for label, raw in states[i % 13::13]:
            warm.from_bytes(raw)
            hot = mpc.solve(p.p0, p.v0, p.a0, p.target, lim, warm=warm)
            try:
                worst = max(worst, check_same_answer(mpc, r, p, cold, hot, precision))
            except AssertionError as exc:
                raise AssertionError(f"{label}: {exc}") from None
            used += hot.iterations != cold.iterations
            # a warm attempt that reaches the cap is redone cold: at most twice the cap
            assert hot.iterations <= 2 * mpc.max_iter
    # the states were really used (a different path to the same answer), not all rejected
    assert used >= 0.2 * len(problems) * len(states) / 13, used
    print(f"{cost} {precision}: worst rel. cost with corrupted states {worst:.2e} "
          f"({used} warm solves took another path than the cold one)")


# ------------------------------------------------------------------ contract details
@pytest.mark.parametrize("precision", PRECISIONS)
def test_empty_state_is_exactly_the_cold_solve(precision):
    mpc = AxisMPC(precision, cost="smooth")
    rng = np.random.default_rng(5)
    warm = mpc.warm_start()
    for p in ref.random_problems(rng, 200):
        lim = AxisLimits(*p.limits)
        cold = mpc.solve(p.p0, p.v0, p.a0, p.target, lim)
        warm.reset()
        hot = mpc.solve(p.p0, p.v0, p.a0, p.target, lim, warm=warm)
        np.testing.assert_array_equal(cold.jerk, hot.jerk)
        assert (cold.status, cold.iterations) == (hot.status, hot.iterations)


@pytest.mark.parametrize("precision", PRECISIONS)
def test_invalid_input_empties_the_state(precision):
    mpc = AxisMPC(precision)
    warm = mpc.warm_start()
    lim = AxisLimits(-10, 10, 3, -5, 5, 60)
    mpc.solve(0.0, 0.0, 0.0, 8.0, lim, warm=warm)
    assert warm.phase == 1 and warm.active
    sol = mpc.solve(math.nan, 0.0, 0.0, 8.0, lim, warm=warm)
    assert sol.status == Status.INVALID_INPUT and warm.phase == 0 and warm.active == ()
    mpc.solve(0.0, 5.0, 0.0, 8.0, lim, warm=warm)            # infeasible start: phase 2
    assert warm.phase == 2


def test_warm_state_must_match_the_precision():
    m64, m32 = AxisMPC("float64"), AxisMPC("float32")
    lim = AxisLimits(-10, 10, 3, -5, 5, 60)
    with pytest.raises(ValueError, match="AxisWarmStart"):
        m64.solve(0.0, 0.0, 0.0, 1.0, lim, warm=m32.warm_start())
    with pytest.raises(ValueError, match="AxisWarmStart"):
        m64.solve(0.0, 0.0, 0.0, 1.0, lim, warm=object())
    with pytest.raises(ValueError, match="bytes"):
        m64.warm_start().from_bytes(b"\0")
    with pytest.raises(ValueError, match="AxisMPC"):
        AxisWarmStart(None)
    # another cost of the same precision is accepted by the type and ignored by the tag
    assert m64.solve(0.0, 0.0, 0.0, 1.0, lim,
                     warm=AxisMPC("float64", cost="smooth").warm_start()).status == Status.SOLVED


# ------------------------------------------------------------------ a warm attempt redone cold
@pytest.fixture(scope="module")
def capped_instance():
    """The packaged costs generated with a cap of 3 active-set changes, so that warm attempts
    that do not end in a verified optimum (cap, or infeasible) are common."""
    from quadmpc_codegen.spec import PACKAGED, DropSpec

    import quadmpc
    from drops import generated

    spec = DropSpec(name="capped", horizon=5, dt=0.08, costs=PACKAGED.costs, max_iter=3)
    return quadmpc.load(generated(spec, "capped-max-iter-3"), "smooth")


@pytest.mark.parametrize("precision", PRECISIONS)
def test_warm_attempt_that_is_not_an_optimum_is_redone_cold(capped_instance, precision):
    """Misleading states (another problem's set) on a capped solver: whenever the warm attempt
    reaches the cap or ends infeasible, the answer is the cold one bit for bit and the
    iterations count both attempts; a warm status is never worse than the cold one."""
    mpc = AxisMPC(precision, instance=capped_instance)
    assert mpc.max_iter == 3
    rng = np.random.default_rng(31)
    problems = ref.random_problems(rng, 600)
    warm, redone, better = mpc.warm_start(), 0, 0
    # optimal sets of other problems, from the uncapped packaged solver (same tables, so the
    # same tag: the capped one accepts them)
    full = AxisMPC(precision, cost="smooth")
    sets, w = [], full.warm_start()
    for q in problems[:100]:
        full.solve(q.p0, q.v0, q.a0, q.target, AxisLimits(*q.limits), warm=w)
        if w.phase == 1 and w.active:
            sets.append(w.to_bytes())
    assert len(sets) >= 20, len(sets)
    for i, p in enumerate(problems):
        lim = AxisLimits(*p.limits)
        cold = mpc.solve(p.p0, p.v0, p.a0, p.target, lim)
        warm.from_bytes(sets[i % len(sets)])              # another problem's set
        had_hard_set = warm.phase == 1
        hot = mpc.solve(p.p0, p.v0, p.a0, p.target, lim, warm=warm)
        assert int(hot.status) <= int(cold.status), (p, cold, hot)
        # per attempt: the cap, plus (warm) the drops of the re-formed set, at most N
        assert hot.iterations <= 2 * mpc.max_iter + mpc.horizon
        if had_hard_set and hot.status != Status.SOLVED:
            # only an optimum comes from a warm phase 1: this is the cold solve (a phase-2
            # state starts phase 2 of a cold phase 1, and its relaxed optimum is verified)
            redone += 1
            np.testing.assert_array_equal(hot.jerk, cold.jerk)
            assert hot.status == cold.status
            assert hot.iterations >= cold.iterations
        better += int(hot.status) < int(cold.status)
    assert redone >= 30, redone                           # the path really ran
    assert better >= 10, better                           # and the states were accepted
    print(f"{precision}: {redone} of {len(problems)} warm solves redone cold, "
          f"{better} warm optima where the cold solve reached the cap")


# ------------------------------------------------------------------ carried by the flight step
class ColdTwin:
    """A Controller (warm start on) that also steps a cold twin from the same memory (all but
    the warm part loaded each step) and the same inputs, and records how the commands and the
    active-set changes differ. The twins' guidance states stay equal: both see the same p0."""

    def __init__(self, vehicle, path, precision, cost, start):
        opts = dict(precision=precision, cost=cost, initial_position=start)
        self.warm = Controller(vehicle, path, **opts)
        self.cold = Controller(vehicle, path, warm_start=False, **opts)
        self.dt, self.path, self.vehicle = self.warm.dt, path, vehicle
        self.diff, self.changes = [], [0, 0]

    def step(self, p, v, a, R, **kw):
        memory = self.warm.memory
        self.cold.load_memory({k: x for k, x in memory.items() if k != "warm"})
        c = self.cold.step(p, v, a, R, **kw)
        w = self.warm.step(p, v, a, R, **kw)
        assert c.status == w.status and all(x.status == y.status for x, y in zip(c.axes, w.axes))
        self.diff.append([abs(c.thrust - w.thrust), *np.abs(np.subtract(c.body_rates, w.body_rates)),
                          *np.abs(np.subtract(c.jerk, w.jerk))])
        self.changes[0] += sum(ax.iterations for ax in c.axes)
        self.changes[1] += sum(ax.iterations for ax in w.axes)
        return w


#: command agreement warm vs cold, relative to the actuator box (f_max, omega_max, j_max): the
#: same QP, solved to the precision's tolerances (float32: the solver's 1e-3 relative cost
#: agreement; measured at most 2.2e-4 of j_max on these flights, float64 1e-12)
FLIGHT_TOL = {"float64": 1e-9, "float32": 1e-3}


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("cost", COSTS)
def test_flight_step_carries_the_warm_start(cost, precision):
    from firmware_sim import scenarios as sc
    from firmware_sim.closed_loop import fly
    from firmware_sim.quadrotor import Quadrotor

    vehicle = sc.report_vehicle()
    box = np.array([vehicle.f_max, *[vehicle.omega_max] * 3, *[0.0] * 3])
    total = [0, 0]
    for kind in ("circle", "sine", "moving"):
        path, start = (None, (0.0, 0.0, 1.0)) if kind == "moving" else sc.report_path(kind)
        twin = ColdTwin(vehicle, path, precision, cost, start)
        plant = Quadrotor(sc.plant_params(vehicle), p0=start, noise=sc.estimate_noise(1))
        fly(twin, plant, 20.0, target_fn=sc.moving_target_state if path is None else None)
        j_max = [lim.j_max for lim in vehicle.axis_limits_for(precision)]
        box[4:] = j_max
        worst = np.max(np.array(twin.diff) / box, axis=0)
        assert np.all(worst <= FLIGHT_TOL[precision]), (kind, worst)
        # what warm start is for (deterministic proxy, not a time)
        assert twin.changes[1] <= twin.changes[0], (kind, twin.changes)
        total = [total[0] + twin.changes[0], total[1] + twin.changes[1]]
        print(f"{cost} {precision} {kind}: {len(twin.diff)} steps, worst command difference "
              f"/ box {worst.max():.1e}, active-set changes cold {twin.changes[0]} warm "
              f"{twin.changes[1]}")
    assert total[1] <= 0.9 * total[0], total


def test_flight_memory_warm_part():
    """memory["warm"] round-trips through load_memory; missing: emptied; a bad shape is
    refused naming "warm"; any bytes of the right size fly (verified, never trusted); a reset
    empties it."""
    from firmware_sim import scenarios as sc

    vehicle = sc.report_vehicle()
    path, start = sc.report_path("circle")
    ctrl = Controller(vehicle, path, initial_position=start)
    state = (np.array(start), np.zeros(3), np.zeros(3), np.eye(3))
    for _ in range(3):
        ctrl.step(*state)
    memory = ctrl.memory
    size = len(memory["warm"][0])
    assert len(memory["warm"]) == 3 and any(any(w[:4]) for w in memory["warm"])
    ctrl.load_memory(memory)
    assert ctrl.memory["warm"] == memory["warm"]
    ctrl.load_memory({k: x for k, x in memory.items() if k != "warm"})
    assert ctrl.memory["warm"] == (bytes(size),) * 3
    for bad in (b"\0" * size, [b"\0" * size] * 2, [b"\0" * (size - 1)] * 3, [1, 2, 3]):
        with pytest.raises(ValueError, match="warm"):
            ctrl.load_memory({**memory, "warm": bad})
    cold = Controller(vehicle, path, initial_position=start, warm_start=False)
    j_max = max(lim.j_max for lim in vehicle.axis_limits_for("float32"))
    rng = np.random.default_rng(4)
    for _ in range(20):
        garbage = tuple(memory["warm"][0][:4] + rng.bytes(size - 4) for _ in range(3))
        ctrl.load_memory({**memory, "warm": garbage})
        cold.load_memory(memory)
        w, c = ctrl.step(*state), cold.step(*state)
        assert w.status == c.status
        np.testing.assert_allclose(w.jerk, c.jerk, rtol=0, atol=FLIGHT_TOL["float32"] * j_max)
        ctrl.reset(start)
        cold.reset(start)
    ctrl.reset_memory()
    assert ctrl.memory["warm"] == (bytes(size),) * 3 and not ctrl.memory["initialized"]
