"""What machine a measurement ran on: the CPU model and clock from /proc/cpuinfo, for the
stamps of the generated tables (docs/measured/, docs/benchmark.md)."""
from __future__ import annotations

import platform
import re

from quadmpc.arguments import read_text


def _cpuinfo() -> str:
    try:
        return read_text("/proc/cpuinfo", 1 << 20)
    except ValueError:        # unreadable, or larger than its bound (ArgumentError)
        return ""


def cpu_model() -> str:
    m = re.search(r"^model name\s*:\s*(.+)$", _cpuinfo(), re.M)
    return m.group(1).strip() if m else (platform.processor() or "unknown")


def cpu_mhz() -> float | None:
    m = re.search(r"^cpu MHz\s*:\s*([\d.]+)$", _cpuinfo(), re.M)
    return float(m.group(1)) if m else None
