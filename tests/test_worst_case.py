"""Bounded work: a seeded dense search of the supported parameter box (firmware/bench/
worst_case.c, docs/worst-case.md) stays well below the iteration cap, and the worst problem
found costs a bounded number of instructions (callgrind: deterministic, not wall time)."""
import json
import shutil
import subprocess
from pathlib import Path

import pytest

from quadmpc import packaged

ROOT = Path(__file__).resolve().parent.parent
DROP = ROOT / "generated"
# Worst seen in the 1e6-sample search + local search (docs/worst-case.md), with headroom; the
# cap itself is the instances' max_iter (100). A regression in the active-set logic shows up
# here first. Keys: the drop's instance names (qmpc_<name>_axis_solve).
# report_f64: 85 on the worst problem found (the thin-QR Goldfarb-Idnani solver takes a longer
# path through the same active sets there), hence 90; still below the cap.
WORST_BOUND = {"report_f64": 90, "report_f32": 90, "smooth_f64": 70, "smooth_f32": 70}
INSTRUCTION_BOUND = 250_000      # one worst-case float32 solve, x86-64 -O2 (measured 140k)

needs_gcc = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")


#: built once per run: with pytest-xdist the tests using them share a worker (conftest.py)
BUILT_ONCE = ("harness",)   # the harness and its seeded search


@pytest.fixture(scope="module")
def harness(tmp_path_factory):
    """gcc -O2 -g -std=c99 -ffp-contract=off generated/src/*.c worst_case.c -lm, through the
    benchmark's builder: the drop's objects at those flags are the benchmark's own (its object
    cache, keyed by compiler, flags and every source and header), compiled once."""
    from quadmpc_tools.bench import harness as bench_harness

    assert bench_harness.build_command("-O2", Path("x.c")).startswith(
        "gcc -O2 -std=c99 -ffp-contract=off -g ")
    return bench_harness.build_harness(tmp_path_factory.mktemp("wc"), "-O2",
                                       ROOT / "firmware" / "bench" / "worst_case.c")


@pytest.fixture(scope="module")
def search(harness):
    out = subprocess.run([str(harness), "30000", "11"], check=True, capture_output=True,
                         text=True, timeout=300).stdout
    return json.loads(out)


@needs_gcc
def test_worst_iterations_below_bound_and_cap(search):
    caps = {f"{cost}_{p}": packaged(cost).max_iter for cost in ("report", "smooth")
            for p in ("f64", "f32")}
    assert search["max_iter_cap"] == max(caps.values()) == 100
    assert set(search["instances"]) == set(WORST_BOUND)
    for name, res in search["instances"].items():
        assert res["max_iter_cap"] == caps[name]
        assert res["worst"] <= WORST_BOUND[name], (name, res["worst"], res["worst_problem"])
        assert res["at_cap_in_sampling"] == 0
        print(f"{name}: mean {res['mean']:.1f}, worst {res['worst']}")


@needs_gcc
@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind not installed")
def test_worst_problem_instruction_count(harness, search):
    name = "report_f32"
    w = search["instances"][name]["worst_problem"]
    args = [str(v) for v in (*w["state"], w["target"], *w["limits"])]
    proc = subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null",
                           f"--toggle-collect=qmpc_{name}_axis_solve", str(harness), "solve", name,
                           *args], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    # the solve the instructions were counted on is the worst problem the search found
    assert json.loads(proc.stdout)["iterations"] == search["instances"][name]["worst"]
    collected = int(next(line for line in proc.stderr.splitlines() if "Collected" in line)
                    .split(":")[1].replace(",", ""))
    assert collected <= INSTRUCTION_BOUND, collected
    print(f"{name} worst problem: {collected:,} instructions")
