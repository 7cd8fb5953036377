"""Where the hand-written C library (csrc/) is: beside this package in an installed wheel,
or at the top of a source checkout."""
from __future__ import annotations

from pathlib import Path

_HERE = Path(__file__).resolve().parent


def csrc_root() -> Path:
    for candidate in (_HERE / "csrc", _HERE.parent / "csrc"):
        if (candidate / "include" / "qmpc_status.h").is_file():
            return candidate
    raise FileNotFoundError("the quadmpc C library (csrc/) is missing from this installation")
