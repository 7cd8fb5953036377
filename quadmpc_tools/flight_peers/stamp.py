"""What a measured file is stamped with: the commit, the machine, the command, the date."""
from __future__ import annotations

import datetime
import os
import platform
import subprocess
from pathlib import Path
from ..machine import cpu_model

REPO = Path(__file__).resolve().parents[2]


def _git(*args: str) -> str | None:
    try:
        return subprocess.run(["git", "-C", str(REPO), *args], capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


def commit() -> str:
    """HEAD, with "+dirty" when tracked files differ from it (the figures are then of code
    no commit holds)."""
    head = _git("rev-parse", "HEAD") or "unknown"
    dirty = _git("status", "--porcelain", "--untracked-files=no")
    return head + ("+dirty" if dirty else "")


def stamp(command: str) -> dict:
    from importlib.metadata import version

    return {"commit": commit(), "cpu_model": cpu_model(), "cores": os.cpu_count(),
            "platform": platform.platform(), "python": platform.python_version(),
            "rotorpy": version("rotorpy"), "command": command,
            "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")}
