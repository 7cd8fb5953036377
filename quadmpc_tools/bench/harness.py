"""Build and run the C benchmark harnesses (firmware/bench/bench_axis.c, bench_flight.c)
against the packaged drop in generated/ (public headers in generated/include, sources and
private headers in generated/src)."""
from __future__ import annotations

import hashlib
import json
import os
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from . import formats
from . import instances as bi
from quadmpc.arguments import read_bounded

ROOT = Path(__file__).resolve().parents[2]
DROP = ROOT / "generated"
DROP_INCLUDE = DROP / "include"
DROP_SRC = DROP / "src"
HARNESS_DIR = ROOT / "firmware" / "bench"
AXIS_SRC = HARNESS_DIR / "bench_axis.c"
FLIGHT_SRC = HARNESS_DIR / "bench_flight.c"
COMMON_H = HARNESS_DIR / "bench_common.h"
BASE_CFLAGS = ["-std=c99", "-ffp-contract=off"]
#: optimization levels compared side by side; the first is the default (all other results)
OPT_LEVELS = ("-O2", "-O3")
CFLAGS = [OPT_LEVELS[0], *BASE_CFLAGS]
#: compiled objects, keyed by a hash of compiler, flags, the source and every drop header and
#: the harnesses' bench_common.h (so a cached object is always the current code); `make clean`
#: removes it
OBJECT_CACHE = ROOT / "build" / "bench-cache"


def rel(path: Path) -> str:
    """A path as the report shows it: relative to the checkout."""
    try:
        return str(Path(path).relative_to(ROOT))
    except ValueError:
        return str(path)


def shown(cmd) -> str:
    """A command line as the report shows it (paths inside the checkout relative to it)."""
    return " ".join(rel(Path(c)) if c.startswith("/") else c for c in cmd)


def build_command(opt: str, source: Path) -> str:
    """The one-line gcc command equivalent to what build_harnesses does (for the report)."""
    return (f"gcc {opt} {' '.join(BASE_CFLAGS)} -g -I{rel(DROP_INCLUDE)} -I{rel(DROP_SRC)} "
            f"{rel(DROP_SRC)}/*.c {rel(source)} -lm")


def missing_sources() -> list[Path]:
    return [p for p in (DROP_INCLUDE, DROP_SRC, AXIS_SRC, FLIGHT_SRC, COMMON_H) if not p.exists()]


def _gcc_version() -> str:
    try:
        return subprocess.run(["gcc", "--version"], capture_output=True, text=True,
                              check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def build_harnesses(build_dir: Path, opt: str = OPT_LEVELS[0],
                    sources=(AXIS_SRC, FLIGHT_SRC)) -> list[Path]:
    """Compile generated/src/*.c at `opt` (in parallel, one job per CPU) and link each harness
    source against those objects. Returns the executables, in the order of `sources`.

    Objects are reused from OBJECT_CACHE when compiler, flags, source, all drop headers and
    bench_common.h are byte-identical to an earlier build."""
    drop_objs, objs = compile_objects(build_dir, opt, sources)
    exes = []
    for src in map(Path, sources):
        exe = Path(build_dir) / src.stem
        cmd = ["gcc", opt, *drop_objs, str(objs[src]), "-lm", "-o", str(exe)]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"linking the C harness failed:\n{' '.join(cmd)}\n{proc.stderr}")
        exes.append(exe)
    return exes


def compile_objects(build_dir: Path, opt: str = OPT_LEVELS[0], sources=(),
                    extra_headers=()) -> tuple[list[str], dict[Path, Path]]:
    """The objects of generated/src/*.c and of `sources` at `opt` (build_harnesses' flags;
    cached as there): (the drop's objects, {source: object}). `extra_headers`: headers outside
    the drop that `sources` include (their directories are added to the include path and
    their content to the cache key)."""
    build_dir = Path(build_dir)
    build_dir.mkdir(parents=True, exist_ok=True)
    extra_headers = [Path(h) for h in extra_headers]
    includes = [f"-I{DROP_INCLUDE}", f"-I{DROP_SRC}"]
    extra_includes = list(dict.fromkeys(f"-I{h.parent}" for h in extra_headers))
    flags = [opt, *BASE_CFLAGS, "-g"]
    base = hashlib.sha256(_gcc_version().encode() + " ".join(flags).encode())
    headers = [*sorted(DROP_INCLUDE.glob("*.h")), *sorted(DROP_SRC.glob("*.h")), COMMON_H]
    for h in headers:
        base.update(h.parent.name.encode() + b"/" + h.name.encode() + read_bounded(h))
    extra = base.copy()          # the key of `sources` (the drop's objects keep `base`)
    for h in extra_headers:
        extra.update(b" ".join(map(str.encode, extra_includes)) + h.name.encode() + read_bounded(h))
    try:
        OBJECT_CACHE.mkdir(parents=True, exist_ok=True)
        cache = OBJECT_CACHE if os.access(OBJECT_CACHE, os.W_OK) else None
    except OSError:
        cache = None
    drop_srcs = sorted(DROP_SRC.glob("*.c"))
    srcs = [*drop_srcs, *map(Path, sources)]

    def compile_one(src: Path):
        own = src not in drop_srcs
        key = (extra if own else base).copy()
        key.update(src.name.encode() + read_bounded(src))
        obj = (cache / f"{src.stem}-{key.hexdigest()[:20]}.o") if cache else build_dir / f"{src.stem}.o"
        if cache and obj.is_file():
            return src, obj, None
        tmp = obj.with_suffix(f".{os.getpid()}.tmp.o")
        cmd = ["gcc", *flags, *includes, *(extra_includes if own else ()), "-c", str(src),
               "-o", str(tmp)]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            return src, obj, f"{' '.join(cmd)}\n{proc.stderr}"
        os.replace(tmp, obj)
        return src, obj, None

    with ThreadPoolExecutor(max_workers=max(1, os.cpu_count() or 1)) as pool:
        built = list(pool.map(compile_one, srcs))
    for _, _, err in built:
        if err:
            raise RuntimeError(f"building the C harness failed:\n{err}")
    objs = {src: obj for src, obj, _ in built}
    return [str(objs[src]) for src in drop_srcs], objs


def build_harness(build_dir: Path, opt: str = OPT_LEVELS[0], source: Path = AXIS_SRC) -> Path:
    """Compile one harness (bench_axis.c or bench_flight.c) with the drop at `opt`."""
    return build_harnesses(build_dir, opt, (source,))[0]


def _check_drop(data: dict, exe: Path) -> None:
    """The harness was built from the same drop the Python binding runs (bit-exact checks
    compare the two)."""
    info = bi.drop_info()
    got = data.get("drop_content_hash")
    if got is not None and got != info["content_hash"]:
        raise RuntimeError(f"{exe}: built from drop {got[:12]}, but the Python binding runs "
                           f"{info['content_hash'][:12]}: reinstall (pip install -e .) or "
                           "regenerate generated/")
    if "horizon" in data and data["horizon"] != info["horizon"]:
        raise RuntimeError(f"{exe}: horizon {data['horizon']} != the instance's {info['horizon']}")


def run_axis_harness(exe: Path, problems_bin: Path, work: Path, m: int, reps: int,
                     label: str = "", tags=bi.INSTANCES) -> dict:
    """Run bench_axis on the instances `tags`: its JSON, per-problem timings and answers,
    keyed by tag."""
    n = bi.horizon()
    timings, solutions = work / f"timings{label}.bin", work / f"solutions{label}.bin"
    cmd = [str(exe), str(problems_bin), "--instances", ",".join(map(bi.c_name, tags)),
           "--reps", str(reps), "--batch-reps", str(reps), "--warmup", "1", "--worst", "10",
           "--timings", str(timings), "--solutions", str(solutions)]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=True)
    data = json.loads(proc.stdout)
    _check_drop(data, exe)
    for tag in tags:                                   # the harness names instances as the drop
        data[tag] = data.pop(bi.c_name(tag))
    t = formats.read_timings(timings, len(tags), m)
    sols = formats.read_solutions(solutions, m, n, len(tags))
    return {"json": data, "cmd": shown(cmd),
            "single_ns": {tag: t[i, 0].copy() for i, tag in enumerate(tags)},
            "min_ns": {tag: t[i, 1].copy() for i, tag in enumerate(tags)},
            "solutions": {tag: sols[i] for i, tag in enumerate(tags)}}


def run_flight_harness(exe: Path, flights_bin: Path, work: Path, steps: int, reps: int,
                       label: str = "", tags=bi.FLIGHT_INSTANCES) -> dict:
    """Run bench_flight on the instances `tags`: its JSON, per-step timings and commands."""
    timings, outputs = work / f"flight_timings{label}.bin", work / f"flight_outputs{label}.bin"
    cmd = [str(exe), str(flights_bin), "--instances", ",".join(map(bi.c_name, tags)),
           "--reps", str(reps), "--warmup", "1", "--timings", str(timings), "--outputs", str(outputs)]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=True)
    data = json.loads(proc.stdout)
    _check_drop(data, exe)
    data["instances"] = {tag: data["instances"][bi.c_name(tag)] for tag in tags}
    t = formats.read_timings(timings, len(tags), steps)
    o = formats.read_flight_outputs(outputs, len(tags), steps)
    return {"json": data, "cmd": shown(cmd),
            "single_ns": {tag: t[i, 0].copy() for i, tag in enumerate(tags)},
            "min_ns": {tag: t[i, 1].copy() for i, tag in enumerate(tags)},
            "outputs": {tag: o[i] for i, tag in enumerate(tags)}}
