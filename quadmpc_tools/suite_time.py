"""What the README's test command costs: runs it, times it (wall and the children's CPU), and
writes docs/measured/suite.{md,json} with the pytest summary and its 20 slowest items.

    python -m quadmpc_tools.suite_time [--out docs/measured] [--python PYTHON]

The command is ``make test PYTHON=<python>`` in the repository, on every core (the Makefile's
JOBS). The stamp names the commit, the machine and the load average at the start: the wall
time is only as good as the machine was idle. The stamp carries no sources hash (any edit of
a test would make it stale; the figure is the suite's cost at that commit)."""
from __future__ import annotations

import argparse
import json
import os
import re
import resource
import subprocess
import sys
import time
from pathlib import Path

from .measured import REPO, stamp

# pytest's last line, with its "=====" frame or without it (-q)
_SUMMARY = re.compile(r"^(?:=+ )?(\d+ (?:passed|failed)\b.*?) in ([\d.]+)s", re.M)
_SLOW = re.compile(r"^\s*([\d.]+)s (call|setup|teardown)\s+(\S+)$", re.M)


def measure(python: str) -> dict:
    cmd = ["make", "test", f"PYTHON={python}"]
    load = os.getloadavg()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    run = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = run.stdout + run.stderr
    summary = _SUMMARY.findall(out)
    return {"command": " ".join(cmd), "exit_status": run.returncode, "wall_s": wall,
            "user_cpu_s": after.ru_utime - before.ru_utime,
            "system_cpu_s": after.ru_stime - before.ru_stime,
            "load_average_at_start": list(load),
            "pytest_summary": summary[-1][0] if summary else None,
            "slowest": [{"seconds": float(s), "phase": ph, "test": name}
                        for s, ph, name in _SLOW.findall(out)][:20],
            "tail": out.strip().splitlines()[-5:]}


def markdown(res: dict) -> str:
    st = res["stamp"]
    lines = [f"# The test suite's cost: `{res['command']}`", "",
             f"Measured at {st['commit']} on {st['cpu_model']} ({st['cores']} cores), "
             f"{st['platform']}, Python {st['python']}, {st['date']}; load average at the "
             f"start {res['load_average_at_start'][0]:.2f}. Written by `{st['command']}`.", "",
             "| exit status | pytest | wall | user CPU | system CPU |", "|---|---|---:|---:|---:|",
             f"| {res['exit_status']} | {res['pytest_summary']} | {res['wall_s'] / 60:.1f} min "
             f"| {res['user_cpu_s'] / 60:.1f} min | {res['system_cpu_s'] / 60:.1f} min |", "",
             "The 20 slowest items (pytest `--durations=20`, seconds on one worker):", "",
             "| s | phase | test |", "|---:|---|---|"]
    lines += [f"| {s['seconds']:.1f} | {s['phase']} | `{s['test']}` |" for s in res["slowest"]]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m quadmpc_tools.suite_time", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=REPO / "docs" / "measured")
    ap.add_argument("--python", default=sys.executable,
                    help="the interpreter make test runs (default: this one)")
    ap.add_argument("--render", action="store_true",
                    help="no run: write suite.md again from --out's suite.json (its output "
                         "tail re-read for the pytest summary)")
    args = ap.parse_args(argv)
    if args.render:
        res = json.loads((args.out / "suite.json").read_text())
        found = _SUMMARY.findall("\n".join(res["tail"]))
        res["pytest_summary"] = found[-1][0] if found else None
    else:
        res = measure(args.python)
        res["stamp"] = stamp("python -m quadmpc_tools.suite_time", [])
        del res["stamp"]["sources"]       # not hashed: the module docstring says why
    args.out.mkdir(parents=True, exist_ok=True)
    tmp_json, tmp_md = args.out / ".suite.json.tmp", args.out / ".suite.md.tmp"
    tmp_json.write_text(json.dumps(res, indent=2) + "\n")
    tmp_md.write_text(markdown(res))
    os.replace(tmp_json, args.out / "suite.json")
    os.replace(tmp_md, args.out / "suite.md")
    print(markdown(res))
    return 0 if res["exit_status"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
