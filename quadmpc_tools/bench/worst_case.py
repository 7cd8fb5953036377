"""Worst-case iteration search over horizons (docs/worst-case.md, firmware/bench/worst_case.c).

    python -m quadmpc_tools.bench.worst_case --out build/worst-case [--horizons 3 5 10 20 40]
                                             [--seeds 1 2 3] [--samples N ...]

For each horizon N the packaged drop's two costs are generated at dt = 0.4 / N (the horizon
length of the packaged drop, as tests/drops.py sweeps it) under the drop name ``qmpc``, so the
harness (which names the packaged instances) builds against it unchanged; then
``worst_case SAMPLES SEED`` runs per seed. Writes ``worst_case.json`` and ``worst_case.md``
(mean and worst active-set changes per instance, the cap, and the headroom) into --out, and
prints the table.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

from .harness import DROP, HARNESS_DIR, ROOT
from quadmpc.arguments import read_text

WORST_CASE_SRC = HARNESS_DIR / "worst_case.c"
#: default samples per seed: the solve time grows ~N^2, so fewer samples at long horizons
DEFAULT_SAMPLES = {3: 1_000_000, 5: 1_000_000, 10: 1_000_000, 20: 300_000, 40: 100_000}
INSTANCES = ("report_f64", "report_f32", "smooth_f64", "smooth_f32")


def drop_for(horizon: int, out: Path) -> Path:
    """The packaged drop at horizon N (dt = 0.4 / N), generated under out/ (the packaged drop
    itself at N = 5)."""
    if horizon == 5:
        return DROP
    from quadmpc_codegen import emit
    from quadmpc_codegen.spec import PACKAGED, DropSpec

    spec = DropSpec(name="qmpc", horizon=horizon, dt=0.4 / horizon, costs=PACKAGED.costs)
    d = out / f"drop_N{horizon}"
    if not (d / "model.json").exists() or emit.drift(d, spec):
        emit.generate(d, spec)
    return d


def build(drop: Path, exe: Path) -> Path:
    exe.parent.mkdir(parents=True, exist_ok=True)
    cmd = ["gcc", "-O2", "-std=c99", "-ffp-contract=off", f"-I{drop / 'include'}",
           f"-I{drop / 'src'}", *sorted(map(str, (drop / "src").glob("*.c"))),
           str(WORST_CASE_SRC), "-lm", "-o", str(exe)]
    subprocess.run(cmd, check=True, capture_output=True)
    return exe


def search(horizons, seeds, samples: dict, out: Path, log=print) -> dict:
    res: dict = {"method": "firmware/bench/worst_case.c: per seed, SAMPLES uniform samples of "
                           "the supported box, then 20,000 shrinking local perturbations of "
                           "the worst", "horizons": {}}
    for n in horizons:
        drop = drop_for(n, out)
        meta = json.loads(read_text(drop / "model.json"))
        exe = build(drop, out / "bin" / f"worst_case_N{n}")
        runs = []
        for seed in seeds:
            log(f"[worst-case] N = {n}, seed {seed}: {samples[n]:,} samples")
            runs.append(json.loads(subprocess.run([str(exe), str(samples[n]), str(seed)],
                                                  check=True, capture_output=True,
                                                  text=True).stdout))
        per = {}
        for name in INSTANCES:
            r = [run["instances"][name] for run in runs]
            worst = max(x["worst"] for x in r)
            cap = r[0]["max_iter_cap"]
            per[name] = {"cap": cap, "mean": sum(x["mean"] for x in r) / len(r),
                         "worst": worst, "headroom": cap / worst - 1 if worst else None,
                         "at_cap_in_sampling": sum(x["at_cap_in_sampling"] for x in r),
                         "worst_problem": max(r, key=lambda x: x["worst"])["worst_problem"]}
        res["horizons"][str(n)] = {"dt": meta["options"]["dt"], "samples_per_seed": samples[n],
                                   "seeds": list(seeds), "instances": per}
    return res


def table(res: dict) -> str:
    lines = ["| N | dt s | samples x seeds | instance | cap | mean | worst | headroom | hit cap |",
             "|---:|---:|---:|---|---:|---:|---:|---:|---:|"]
    for n, h in res["horizons"].items():
        for name, r in h["instances"].items():
            head = f"{100 * r['headroom']:.0f} %" if r["headroom"] is not None else "–"
            lines.append(f"| {n} | {h['dt']:.3g} | {h['samples_per_seed']:,} x "
                         f"{len(h['seeds'])} | {name} | {r['cap']} | {r['mean']:.1f} | "
                         f"{r['worst']} | {head} | {r['at_cap_in_sampling']} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m quadmpc_tools.bench.worst_case",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "build" / "worst-case")
    ap.add_argument("--horizons", type=int, nargs="+", default=[3, 5, 10, 20, 40])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--samples", type=int, nargs="+", default=None,
                    help="samples per seed, one per horizon (default: "
                         f"{DEFAULT_SAMPLES})")
    a = ap.parse_args(argv)
    samples = dict(DEFAULT_SAMPLES)
    if a.samples:
        if len(a.samples) != len(a.horizons):
            ap.error("--samples needs one count per horizon")
        samples.update(zip(a.horizons, a.samples))
    for n in a.horizons:
        samples.setdefault(n, 100_000)
    a.out.mkdir(parents=True, exist_ok=True)
    res = search(a.horizons, a.seeds, samples, a.out,
                 log=lambda m: print(m, file=sys.stderr, flush=True))
    (a.out / "worst_case.json").write_text(json.dumps(res, indent=2) + "\n")
    md = table(res)
    (a.out / "worst_case.md").write_text(md)
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
