"""The shared C vocabulary as Python enums, read from the packaged binding (never copied):
solve statuses, input errors, guidance modes and command health flags. Every drop shares
these values (they come from the same csrc/include/qmpc_status.h)."""
from __future__ import annotations

import enum

from ._native import ffi, lib


def _name(fn, code: int) -> str:
    return ffi.string(fn(code)).decode()


Status = enum.IntEnum("Status", {_name(lib.qmpc_status_name, c).upper(): c
                                 for c in range(lib.QMPC_STATUS_COUNT)})
Status.__doc__ = "Outcome of a solve or flight step (qmpc_status_t)."

Error = enum.IntEnum("Error", {_name(lib.qmpc_error_name, c): c
                               for c in range(lib.QMPC_ERROR_COUNT)
                               if _name(lib.qmpc_error_name, c) != "unknown"})   # unassigned
Error.__doc__ = "Why an input was refused (qmpc_error_t); OK when it was not."

GuidanceMode = enum.IntEnum("GuidanceMode", {_name(lib.qmpc_guidance_mode_name, c).upper(): c
                                             for c in range(lib.QMPC_GUIDANCE_MODE_COUNT)})
GuidanceMode.__doc__ = "What the guidance used as the virtual target point (qmpc_guidance_mode_t)."

Health = enum.IntFlag("Health", {name[len("QMPC_HEALTH_"):]: getattr(lib, name)
                                 for name in sorted(dir(lib)) if name.startswith("QMPC_HEALTH_")})
Health.__doc__ = "Conditions a flight command reports (QMPC_HEALTH_* bits)."

PATH_KINDS = {name[len("QMPC_PATH_"):].lower(): getattr(lib, name)
              for name in dir(lib) if name.startswith("QMPC_PATH_")}


def status_name(status: int) -> str:
    return _name(lib.qmpc_status_name, int(status))


def error_name(error: int) -> str:
    return _name(lib.qmpc_error_name, int(error))


__all__ = ["Error", "GuidanceMode", "Health", "PATH_KINDS", "Status", "error_name",
           "status_name"]
