"""Bounded work: a seeded dense search of the supported parameter box (firmware_sim/c/
worst_case.c, docs/worst-case.md) stays well below the iteration cap, and the worst problem
found costs a bounded number of instructions (callgrind: deterministic, not wall time)."""
import json
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
GEN = ROOT / "generated"
# Worst seen in the 1e6-sample search + local search (docs/worst-case.md), with headroom; the
# cap itself is 100. A regression in the active-set logic shows up here first.
WORST_BOUND = {"f64": 80, "f32": 90, "s64": 70, "s32": 70}
INSTRUCTION_BOUND = 250_000      # one worst-case float32 solve, x86-64 -O2 (measured 140k)


@pytest.fixture(scope="module")
def harness(tmp_path_factory):
    exe = tmp_path_factory.mktemp("wc") / "worst_case"
    subprocess.run(["gcc", "-O2", "-g", "-std=c99", "-ffp-contract=off", f"-I{GEN}",
                    *sorted(map(str, GEN.glob("*.c"))), str(ROOT / "firmware_sim/c/worst_case.c"),
                    "-lm", "-o", str(exe)], check=True, capture_output=True)
    return exe


@pytest.fixture(scope="module")
def search(harness):
    out = subprocess.run([str(harness), "30000", "11"], check=True, capture_output=True,
                         text=True, timeout=300).stdout
    return json.loads(out)


def test_worst_iterations_below_bound_and_cap(search):
    assert search["max_iter_cap"] == 100
    for tag, res in search["instances"].items():
        assert res["worst"] <= WORST_BOUND[tag], (tag, res["worst"], res["worst_problem"])
        assert res["at_cap_in_sampling"] == 0
        print(f"{tag}: mean {res['mean']:.1f}, worst {res['worst']}")


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind not installed")
def test_worst_problem_instruction_count(harness, search):
    w = search["instances"]["f32"]["worst_problem"]
    args = [str(v) for v in (*w["state"], w["target"], *w["limits"])]
    proc = subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null",
                           "--toggle-collect=qmpc_f32_axis_solve", str(harness), "solve", "f32",
                           *args], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    collected = int(next(line for line in proc.stderr.splitlines() if "Collected" in line)
                    .split(":")[1].replace(",", ""))
    assert collected <= INSTRUCTION_BOUND, collected
