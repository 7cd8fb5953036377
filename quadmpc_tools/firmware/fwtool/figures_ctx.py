"""fwtool figures: the shared context (build directory, instance names) and the table helpers."""
from __future__ import annotations

import contextlib
import datetime
import io
import json
import math
import re
import subprocess
from argparse import Namespace
from dataclasses import dataclass, field
from pathlib import Path

from .size import member_group
from quadmpc.arguments import read_text


FWTOOL = "python -m quadmpc_tools.firmware.fwtool"
AXIS_ENTRY = "qmpc_report_f32_axis_solve"
FLIGHT_ENTRY = "qmpc_smooth_f32_flight_step"
FLIGHT_SOLVE = "qmpc_smooth_f32_axis_solve_warm"   # what the flight step calls (warm start)
GUIDANCE_ENTRY = "qmpc_f32_guidance_update"
STATUS = {0: "solved", 1: "infeasible", 2: "max_iter", 3: "invalid input"}
PATH_KINDS = {1: "line", 2: "circle", 3: "sine", 4: "polyline"}
GROUP_TITLES = {None: "shared (status, version)",
                "f32": "f32 precision level, shared by both costs (paths, guidance, flight map, …)",
                "report_f32": "report_f32 instance (axis solve, flight step, CasADi maps)",
                "smooth_f32": "smooth_f32 instance (axis solve, flight step, CasADi maps)",
                "f64": "f64 precision", "report_f64": "report_f64 instance",
                "smooth_f64": "smooth_f64 instance"}
# Token of chain_ok in a flight output line: kind, status, error, chain_ok (replay.c).
CHAIN_OK_TOKEN = 3


class Missing(Exception):
    """An input of a section is not in the build directory."""

    def __init__(self, path: Path, target: str) -> None:
        super().__init__(f"not measured: `{path}` is missing (`make -C firmware {target}`)")


@dataclass
class Ctx:
    build: Path
    generated: Path
    firmware: Path
    cross: str
    host_cc: str
    qemu: str
    mhz: float
    cpi: float
    libm_samples: int
    data: dict = field(default_factory=dict)
    work: Path = field(init=False)

    def __post_init__(self) -> None:
        self.work = self.build / "figures"

    def bin(self, name: str) -> str:
        return f"{self.cross}{name}"

    def need(self, path: Path, target: str) -> Path:
        if not path.exists():
            raise Missing(rel(path), target)
        return path

    @property
    def arm(self) -> Path:
        return self.build / "arm"

    @property
    def sil(self) -> Path:
        return self.build / "sil"


#: paths in the commands are shown relative to this directory (the checkout, set by main)
DISPLAY_ROOT = Path.cwd()


def rel(path: Path | str) -> str:
    p = Path(path).resolve()
    try:
        return str(p.relative_to(DISPLAY_ROOT.resolve()))
    except ValueError:
        return str(p)


def n(x: float) -> str:
    """Thousands separator, no decimals."""
    return f"{x:,.0f}"


def table(head: list[str], rows: list[list], align: str = "") -> list[str]:
    align = align or "l" + "r" * (len(head) - 1)
    sep = ["---:" if a == "r" else "---" for a in align]
    return ["| " + " | ".join(head) + " |", "| " + " | ".join(sep) + " |",
            *("| " + " | ".join(str(c) for c in r) + " |" for r in rows)]


def quiet(fn, args: Namespace) -> int:
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        return fn(args)


def pct(values: list[float], q: float) -> float:
    """Nearest-rank percentile."""
    s = sorted(values)
    return s[max(0, math.ceil(q * len(s)) - 1)]


def us(instructions: float, ctx: Ctx) -> str:
    return f"{instructions * ctx.cpi / ctx.mhz:,.0f} µs"


def lines(path: Path) -> list[str]:
    return read_text(path).splitlines()


def error_names(ctx: Ctx) -> dict[int, str]:
    """qmpc_error_t values -> names, from the drop's qmpc_status.h."""
    text = read_text(ctx.generated / "include" / "qmpc_status.h")
    return {int(v): name for name, v in re.findall(r"\b(QMPC_(?:OK|ERR_[A-Z0-9_]+))\s*=\s*(\d+)",
                                                   text)}


def max_iter(ctx: Ctx) -> int:
    """The solver's active-set change cap (the drop's model.json)."""
    return int(json.loads(read_text(ctx.generated / "model.json"))["options"]["max_iter"])


def control_period(ctx: Ctx) -> float:
    text = read_text(ctx.generated / "include" / "qmpc_f32_config.h")
    return float(re.search(r"#define QMPC_F32_DT\s+([0-9.eE+-]+)", text).group(1))


# ------------------------------------------------------------------------------------------
# provenance
# ------------------------------------------------------------------------------------------

def provenance(ctx: Ctx) -> list[str]:
    def first_line(cmd: list[str]) -> str:
        try:
            return subprocess.run(cmd, capture_output=True, text=True,
                                  timeout=30).stdout.splitlines()[0].strip()
        except (OSError, IndexError, subprocess.SubprocessError):
            return "unknown"
    model = json.loads(read_text(ctx.generated / "model.json"))
    commit = first_line(["git", "-C", str(ctx.generated), "describe", "--always", "--dirty"])
    out = [f"- generated/: quadmpc {model.get('quadmpc_version', '?')}, content hash "
           f"`{model.get('content_hash', '?')[:16]}`, git `{commit}`",
           f"- {first_line([ctx.bin('gcc'), '--version'])}; {first_line([ctx.qemu, '--version'])}",
           f"- {first_line([ctx.host_cc, '--version'])} (host replay); written "
           f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC"]
    ctx.data["provenance"] = {"content_hash": model.get("content_hash"), "git": commit}
    return out


# ------------------------------------------------------------------------------------------
# flash and RAM
# ------------------------------------------------------------------------------------------

def group_totals(rows) -> dict:
    groups: dict = {}
    for text, data, bss, name in rows:
        g = groups.setdefault(member_group(name), [0, 0, 0, 0])
        g[0] += text
        g[1] += data
        g[2] += bss
        g[3] += 1
    return groups


