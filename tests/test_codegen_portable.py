"""Generation does not depend on the CPU: the packaged drop and a user drop are byte-identical
under every OpenBLAS kernel this machine can run, with 1 and 2 BLAS threads, and the packaged
one equals the committed generated/ (so a machine of another kind reproduces ours).

Each configuration is a fresh interpreter (OpenBLAS picks its kernel when numpy loads), which
prints a sha256 per generated file. A kernel whose instructions this CPU lacks (SkylakeX
needs AVX-512) dies with SIGILL: it is left out and named in the skip list, but at least three
distinct kernels must run.
"""
from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

pytest.importorskip("casadi")

ROOT = Path(__file__).resolve().parent.parent
KERNELS = ("Prescott", "Sandybridge", "Haswell", "SkylakeX", "Zen")
THREADS = (1, 2)

# Renders the packaged drop and a user drop of another horizon, step and weights, and prints
# {drop: {file: sha256}} and the kernel OpenBLAS really runs.
SCRIPT = r"""
import hashlib, json, sys
sys.path.insert(0, sys.argv[1])
import threadpoolctl
from codegen.emit import render
from codegen.spec import PACKAGED, DropSpec, Weights
user = DropSpec(name="probe", horizon=12, dt=0.05,
                costs={"probe": Weights(position=2.0, velocity=0.3, acceleration=0.01,
                                        jerk=3e-5)})
out = {"kernel": [i.get("architecture") for i in threadpoolctl.threadpool_info()
                  if i.get("internal_api") == "openblas"]}
for spec in (PACKAGED, user):
    files, _ = render(spec)
    out[spec.name] = {rel: hashlib.sha256(text.encode()).hexdigest()
                      for rel, text in files.items()}
print(json.dumps(out))
"""


def _run(kernel: str, threads: int) -> dict | None:
    env = dict(os.environ, OPENBLAS_CORETYPE=kernel, OPENBLAS_NUM_THREADS=str(threads),
               OMP_NUM_THREADS=str(threads))
    proc = subprocess.run([sys.executable, "-c", SCRIPT, str(ROOT)], env=env,
                          capture_output=True, text=True, timeout=600)
    if proc.returncode == -signal.SIGILL:
        return None                      # this CPU cannot run the kernel
    assert proc.returncode == 0, f"{kernel}/{threads}: {proc.stderr[-2000:]}"
    return json.loads(proc.stdout.splitlines()[-1])


#: built once per run: with pytest-xdist the tests using them share a worker (conftest.py)
BUILT_ONCE = ("renders",)   # the renders under every OpenBLAS kernel


@pytest.fixture(scope="module")
def renders() -> dict[tuple[str, int], dict | None]:
    pytest.importorskip("threadpoolctl")
    configs = [(k, t) for k in KERNELS for t in THREADS]
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(lambda c: _run(*c), configs))
    return dict(zip(configs, results))


def _committed() -> dict[str, str]:
    gen = ROOT / "generated"
    return {str(p.relative_to(gen)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in gen.rglob("*") if p.is_file()}


def test_enough_kernels_ran(renders):
    ran = {tuple(r["kernel"]) for r in renders.values() if r is not None}
    assert len(ran) >= 3, f"only {ran} ran; skipped: " \
        f"{[c for c, r in renders.items() if r is None]}"


def test_packaged_drop_is_the_committed_one_under_every_kernel(renders):
    committed = _committed()
    for config, r in renders.items():
        if r is None:
            continue
        got = r["qmpc"]
        diff = sorted(rel for rel in set(got) | set(committed)
                      if got.get(rel) != committed.get(rel))
        assert not diff, f"kernel {config} ({r['kernel']}) writes other bytes: {diff}"


def test_user_drop_is_the_same_under_every_kernel(renders):
    ran = {c: r["probe"] for c, r in renders.items() if r is not None}
    first_config, first = next(iter(ran.items()))
    for config, got in ran.items():
        diff = sorted(rel for rel in set(got) | set(first) if got.get(rel) != first.get(rel))
        assert not diff, f"{config} and {first_config} differ in {diff}"
