"""What a measured file is stamped with: the commit, the machine, the command, the date, the
RotorPy version and the sources hash of the files the comparison depends on
(quadmpc_tools/measured.py)."""
from __future__ import annotations

from .. import measured

#: what the comparison's figures depend on: the packaged drop, the C flight step, the RotorPy
#: plant wrapper, and this tool
SOURCES = (measured.DROP, *measured.FLIGHT_C, "firmware_sim/rotorpy_plant.py",
           "quadmpc_tools/flight_peers/*.py")


def stamp(command: str) -> dict:
    from importlib.metadata import version

    return measured.stamp(command, SOURCES, rotorpy=version("rotorpy"))
