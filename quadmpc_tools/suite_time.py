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
from .outputs import RunOutput, dumps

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


OUTPUTS = ("suite.json", "suite.md")


def write(res: dict, staged) -> None:
    text = dumps(res)                     # strict JSON, as every measured table
    staged.path("suite.json").write_text(text, encoding="utf-8")
    staged.path("suite.md").write_text(markdown(json.loads(text)), encoding="utf-8")
    staged.commit()


def main(argv=None) -> int:
    import click

    prog = "python -m quadmpc_tools.suite_time"
    ap = argparse.ArgumentParser(prog=prog, description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=REPO / "docs" / "measured")
    ap.add_argument("--python", default=sys.executable,
                    help="the interpreter make test runs (default: this one)")
    ap.add_argument("--render", action="store_true",
                    help="no run: write suite.md again from --out's suite.json (its output "
                         "tail re-read for the pytest summary)")
    args = ap.parse_args(argv)
    try:
        # --out checked and locked before the suite's minutes, not after them
        with RunOutput(args.out, expected=OUTPUTS) as staged:
            if args.render:
                res = json.loads((args.out / "suite.json").read_text())
                found = _SUMMARY.findall("\n".join(res["tail"]))
                res["pytest_summary"] = found[-1][0] if found else None
            else:
                res = measure(args.python)
                res["stamp"] = stamp(prog, [])
                del res["stamp"]["sources"]   # not hashed: the module docstring says why
            write(res, staged)
    except click.BadParameter as exc:     # --out refused (taken names, the lock, unwritable)
        ap.error(f"--out: {exc.message}")
    except click.ClickException as exc:   # the outputs could not be moved in
        print(f"{prog}: error: {exc.format_message()}", file=sys.stderr)
        return 1
    print(markdown(res))
    return 0 if res["exit_status"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
