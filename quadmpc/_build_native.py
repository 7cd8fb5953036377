"""cffi (API mode, out-of-line) builder for quadmpc._native.

Compiles every C file in generated/ into one extension, so the float32 and float64 solver
instances live side by side under their prefixes, exactly as they would in firmware. The
cdef is derived from the same public headers the firmware includes (preprocessor lines and
C++ guards stripped, dimension macros substituted), so the binding cannot drift from them.
"""
from __future__ import annotations

import re
from pathlib import Path

from cffi import FFI

ROOT = Path(__file__).resolve().parent.parent
GENERATED = ROOT / "generated"
PUBLIC_HEADERS = ("qmpc_status.h", "qmpc_{tag}_config.h", "qmpc_{tag}_axis.h",
                  "qmpc_{tag}_guidance.h", "qmpc_{tag}_flight.h")
TAGS = ("f64", "f32", "s64", "s32")


def _macros(text: str) -> dict[str, str]:
    """Integer #defines of the config headers (e.g. QMPC_F64_N)."""
    return dict(re.findall(r"^#define\s+(QMPC_\w+)\s+(-?\d+)\s*$", text, flags=re.M))


def public_cdef() -> str:
    seen: set[str] = set()
    headers: list[Path] = []
    for tag in TAGS:
        for pattern in PUBLIC_HEADERS:
            path = GENERATED / pattern.format(tag=tag)
            if path.exists() and path.name not in seen:
                seen.add(path.name)
                headers.append(path)
    macros: dict[str, str] = {}
    for path in headers:
        macros.update(_macros(path.read_text()))
    out: list[str] = []
    for path in headers:
        text = re.sub(r"/\*.*?\*/", "", path.read_text(), flags=re.S)
        for line in text.splitlines():
            stripped = line.strip()
            # preprocessor lines and the extern "C" { ... } guard's braces (only lone braces)
            if stripped.startswith("#") or stripped in ('extern "C" {', "}"):
                continue
            out.append(line)
    body = "\n".join(out)
    for name, value in sorted(macros.items(), key=lambda kv: -len(kv[0])):
        body = re.sub(rf"\b{name}\b", value, body)
    return body


ffibuilder = FFI()
ffibuilder.cdef(public_cdef())
ffibuilder.set_source(
    "quadmpc._native",
    '#include "qmpc.h"\n',
    sources=sorted(str(p.relative_to(ROOT)) for p in GENERATED.glob("*.c")),
    include_dirs=["generated"],
    # -ffp-contract=off: no FMA fusion, so the binding is bit-identical to the firmware build
    extra_compile_args=["-std=c99", "-O2", "-fno-fast-math", "-ffp-contract=off"],
    libraries=["m"],
)

if __name__ == "__main__":
    ffibuilder.compile(verbose=True)
