"""The generated C under AddressSanitizer + UndefinedBehaviorSanitizer, both instances, and
under valgrind memcheck: random, boundary and poisoned (NaN/Inf/huge) inputs."""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
GEN = ROOT / "generated"
WARN = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-Wno-unused-parameter"]


def build(tmp_path: Path, name: str, flags: list[str]) -> Path:
    exe = tmp_path / name
    sources = sorted(str(p) for p in (GEN / "src").glob("*.c")) + [
        str(ROOT / "tests/c/axis_sanitize.c")]
    subprocess.run(["gcc", *WARN, *flags, f"-I{GEN / 'include'}", f"-I{GEN / 'src'}", *sources,
                    "-o", str(exe), "-lm"],
                   check=True, capture_output=True, text=True)
    return exe


def run_counts(cmd: list[str]) -> dict[str, tuple[int, int]]:
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert "runtime error" not in proc.stderr and "ERROR:" not in proc.stderr, proc.stderr
    counts = {}
    for line in proc.stdout.splitlines():
        name, f64, f32 = line.split()
        counts[name] = (int(f64.split("=")[1]), int(f32.split("=")[1]))
    return counts


def test_asan_ubsan_clean(tmp_path):
    exe = build(tmp_path, "axis_san", ["-O1", "-g", "-fsanitize=address,undefined",
                                       "-fno-sanitize-recover=all", "-fno-omit-frame-pointer"])
    counts = run_counts([str(exe), "20000"])
    assert counts["invalid_input"][0] >= 1000 and counts["invalid_input"][1] >= 1000
    assert counts["solved"][0] > 1000 and counts["infeasible"][0] > 1000


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind not installed")
def test_valgrind_memcheck_clean(tmp_path):
    exe = build(tmp_path, "axis_vg", ["-O2", "-g"])
    run_counts(["valgrind", "--error-exitcode=1", "--quiet", str(exe), "2000"])
