"""libFuzzer targets over the generated C (tests/fuzz/): a short, seeded run of each target
plus a replay of every saved crash input (tests/fuzz/regressions/), all under ASan + UBSan.

The long campaign is `make fuzz` (bash tests/fuzz/run_fuzz.sh 600); docs/reliability.md has
the numbers. Here each target runs a fixed number of inputs (RUNS; FUZZ_RUNS overrides both)
with -seed=1 from the checked-in corpus and must exit 0: a fixed count, not a time budget, so
the run is the same on a fast and a slow machine and a CI failure replays here (FUZZ_SECONDS,
default 120, only caps a very slow machine). The execution count and coverage libFuzzer
reports are printed.

clang without libFuzzer fails the module with a clear message; QUADMPC_SKIP_FUZZ=1 skips it.
"""
from __future__ import annotations

import base64
import os
import re
import shutil
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
GEN = ROOT / "generated"
FUZZ = ROOT / "tests" / "fuzz"
TARGETS = ("axis", "flight")
MAX_LEN = {"axis": 512, "flight": 2048}
SECONDS = int(os.environ.get("FUZZ_SECONDS", "120"))
#: inputs per target: about 15-20 s each on a 2-core CI machine
RUNS = {t: int(os.environ.get("FUZZ_RUNS", n)) for t, n in (("axis", 8000), ("flight", 600))}
CC = os.environ.get("CC", "clang")
SAN = ["-fsanitize=fuzzer,address,undefined", "-fno-sanitize-recover=all",
       "-fno-omit-frame-pointer"]
CFLAGS = ["-g", "-O1", "-std=c99", "-Wall", "-Wextra", f"-I{GEN / 'include'}", f"-I{GEN / 'src'}"]
ENV = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:symbolize=1",
           UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1")
SIGNATURE = re.compile(r"runtime error.*|property violated.*|ERROR: \w+Sanitizer.*|"
                       r"ERROR: libFuzzer.*")


def _skip_or_fail(message: str):
    if os.environ.get("QUADMPC_SKIP_FUZZ") == "1":
        pytest.skip(f"{message} (QUADMPC_SKIP_FUZZ=1)")
    pytest.fail(f"{message}. Install clang with libFuzzer (Debian: apt-get install clang) or "
                "set CC; QUADMPC_SKIP_FUZZ=1 skips these tests.", pytrace=False)


#: built once per run: with pytest-xdist the tests using them share a worker (conftest.py)
BUILT_ONCE = ("fuzzers",)   # the sanitized libFuzzer builds


@pytest.fixture(scope="module")
def fuzzers(tmp_path_factory) -> dict[str, Path]:
    if os.environ.get("QUADMPC_SKIP_FUZZ") == "1":
        pytest.skip("QUADMPC_SKIP_FUZZ=1")
    if shutil.which(CC) is None:
        _skip_or_fail(f"{CC} not found: the libFuzzer targets need clang")
    out = tmp_path_factory.mktemp("fuzz")
    probe = out / "probe.c"
    probe.write_text("int LLVMFuzzerTestOneInput(const unsigned char *d, unsigned long n)"
                     " { (void)d; (void)n; return 0; }\n")
    r = subprocess.run([CC, "-fsanitize=fuzzer,address,undefined", str(probe), "-o",
                        str(out / "probe")], capture_output=True, text=True)
    if r.returncode != 0:
        _skip_or_fail(f"{CC} cannot link -fsanitize=fuzzer (no libFuzzer runtime): "
                      f"{r.stderr.strip()[-500:]}")
    # the drop's sources are compiled once (one job per CPU) with the flags of both targets
    # and linked into each: the same objects a one-command build of each target makes
    sources = [*sorted((GEN / "src").glob("*.c")), *(FUZZ / f"fuzz_{t}.c" for t in TARGETS)]

    def compile_one(src: Path) -> Path:
        obj = out / f"{src.stem}.o"
        r = subprocess.run([CC, *CFLAGS, *SAN, "-c", str(src), "-o", str(obj)],
                           capture_output=True, text=True)
        assert r.returncode == 0, f"compiling {src.name} failed:\n{r.stderr[-4000:]}"
        return obj

    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        objs = dict(zip(sources, pool.map(compile_one, sources)))
    drop = [str(objs[s]) for s in sources[:-len(TARGETS)]]
    bins = {}
    for t in TARGETS:
        exe = out / f"fuzz_{t}"
        r = subprocess.run([CC, *SAN, *drop, str(objs[FUZZ / f"fuzz_{t}.c"]), "-lm",
                            "-o", str(exe)], capture_output=True, text=True)
        assert r.returncode == 0, f"linking fuzz_{t} failed:\n{r.stderr[-4000:]}"
        bins[t] = exe
    return bins


def _signature(log: str) -> str:
    m = SIGNATURE.search(log)
    return m.group(0) if m else log.strip().splitlines()[-1] if log.strip() else "?"


def _stats(log: str) -> dict[str, int]:
    """Executions, edge coverage and features from libFuzzer's output."""
    stats = {}
    m = re.search(r"stat::number_of_executed_units:\s*(\d+)", log)
    done = re.findall(r"^#(\d+)\s+(?:DONE|INITED|NEW|REDUCE|pulse)\s+cov: (\d+) ft: (\d+)",
                      log, re.M)
    if m:
        stats["executions"] = int(m.group(1))
    if done:
        n, cov, ft = done[-1]
        stats.setdefault("executions", int(n))
        stats["cov"], stats["ft"] = int(cov), int(ft)
    return stats


@pytest.mark.parametrize("target", TARGETS)
def test_fuzz_briefly(fuzzers, target, tmp_path, capsys):
    """Seeded short run from the checked-in seed corpus: no crash, no property violation."""
    corpus = tmp_path / "corpus"
    corpus.mkdir()
    for seed in sorted((FUZZ / "corpus" / target).glob("*")):
        shutil.copy(seed, corpus / seed.name)
    artifacts = tmp_path / "artifacts"
    artifacts.mkdir()
    cmd = [str(fuzzers[target]), f"-runs={RUNS[target]}", f"-max_total_time={SECONDS}", "-seed=1",
           f"-max_len={MAX_LEN[target]}", "-len_control=0", "-print_final_stats=1",
           "-timeout=10", f"-artifact_prefix={artifacts}/", str(corpus)]
    r = subprocess.run(cmd, capture_output=True, text=True, env=ENV, timeout=SECONDS + 300)
    log = r.stderr
    stats = _stats(log)
    with capsys.disabled():
        print(f"\n[fuzz_{target}] -runs={RUNS[target]} -seed=1: {stats.get('executions', '?')} "
              f"executions, cov {stats.get('cov', '?')} edges, ft {stats.get('ft', '?')} "
              f"features, corpus {len(list(corpus.iterdir()))} inputs, exit {r.returncode}")
    if r.returncode != 0:
        crash = sorted(artifacts.glob("*"))
        where = ""
        if crash:
            keep = FUZZ / "regressions"
            where = (f"\ncrash input {crash[0]} (base64 "
                     f"{base64.b64encode(crash[0].read_bytes()).decode()}); keep it as "
                     f"{keep}/{target}-NAME and replay with "
                     f"QMPC_FUZZ_VERBOSE=1 fuzz_{target} FILE")
        pytest.fail(f"fuzz_{target} found a failure: {_signature(log)}{where}\n"
                    f"--- libFuzzer log tail ---\n{log[-3000:]}", pytrace=False)
    assert stats.get("executions", 0) > 0, log[-2000:]


REGRESSIONS = sorted(p for p in (FUZZ / "regressions").glob("*") if p.is_file())


def _replay_targets(path: Path) -> tuple[str, ...]:
    for t in TARGETS:
        if path.name.startswith(f"{t}-"):
            return (t,)
    return TARGETS


@pytest.mark.parametrize("path", REGRESSIONS, ids=[p.name for p in REGRESSIONS])
def test_regression_input_runs_clean(fuzzers, path):
    """Every crash input ever found is kept and must replay clean (tests/fuzz/regressions/)."""
    for t in _replay_targets(path):
        r = subprocess.run([str(fuzzers[t]), "-runs=1", str(path)], capture_output=True,
                           text=True, env=dict(ENV, QMPC_FUZZ_VERBOSE="1"), timeout=120)
        if r.returncode != 0:
            decoded = "\n".join(line for line in r.stderr.splitlines()
                                if line.startswith(("  ", "d case", "f case", "decoded"))
                                and not line.lstrip().startswith("#"))
            pytest.fail(f"fuzz_{t} {path.name}: {_signature(r.stderr)}\n{decoded[-3000:]}",
                        pytrace=False)


def test_regression_corpus_is_not_empty():
    """The regression directory exists and is replayed (it only ever grows)."""
    assert (FUZZ / "regressions").is_dir()
    assert REGRESSIONS, "tests/fuzz/regressions/ is empty"
