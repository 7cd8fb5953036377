"""Shared helpers of the firmware tools: failed checks, running binutils, JSON output."""
from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path


class CheckFailed(Exception):
    pass


def tool(name: str) -> str:
    path = shutil.which(name)
    if path is None:
        raise CheckFailed(f"required tool '{name}' not found on PATH (Debian: apt-get install "
                          "gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm)")
    return path


def run(cmd: list[str], **kw) -> str:
    cmd = [tool(cmd[0]), *cmd[1:]]
    proc = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if proc.returncode != 0:
        raise CheckFailed(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr}")
    return proc.stdout


def emit_json(path: str | None, data: dict) -> None:
    if path:
        Path(path).write_text(json.dumps(data, indent=2, sort_keys=True) + "\n")
