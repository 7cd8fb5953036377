"""fwtool symbols: forbidden external references (heap, stdio, exit, double precision) of
every library member."""
from __future__ import annotations

import re
import sys

from .common import emit_json, run

# C99 <math.h> double functions; their float twins (name + "f") are allowed.
LIBM_DOUBLE = {
    "acos", "acosh", "asin", "asinh", "atan", "atan2", "atanh", "cbrt", "ceil", "copysign",
    "cos", "cosh", "erf", "erfc", "exp", "exp2", "expm1", "fabs", "fdim", "floor", "fma",
    "fmax", "fmin", "fmod", "frexp", "hypot", "ilogb", "ldexp", "lgamma", "llrint", "llround",
    "log", "log10", "log1p", "log2", "logb", "lrint", "lround", "modf", "nan", "nearbyint",
    "nextafter", "nexttoward", "pow", "remainder", "remquo", "rint", "round", "scalbln",
    "scalbn", "sin", "sinh", "sqrt", "tan", "tanh", "tgamma", "trunc", "sincos",
}
LIBM_FLOAT = {name + "f" for name in LIBM_DOUBLE}
LIBM_LONG_DOUBLE = {name + "l" for name in LIBM_DOUBLE}
HEAP = {"malloc", "calloc", "realloc", "free", "aligned_alloc", "posix_memalign", "memalign",
        "_malloc_r", "_calloc_r", "_realloc_r", "_free_r", "_sbrk", "sbrk"}
STDIO = {"printf", "fprintf", "sprintf", "snprintf", "vprintf", "vfprintf", "vsprintf",
         "vsnprintf", "puts", "fputs", "putchar", "fputc", "putc", "fwrite", "fopen", "fclose",
         "fflush", "scanf", "sscanf", "fscanf", "iprintf", "siprintf", "_printf_r", "_puts_r",
         "perror", "_write", "_read", "_open", "_close"}
PROCESS = {"exit", "_exit", "_Exit", "abort", "atexit", "__assert_func", "__assert",
           "__stack_chk_fail", "longjmp", "setjmp", "signal", "raise"}
# AEABI / libgcc helpers that are fine on a Cortex-M4F (integer, 64-bit integer, memory, and
# single-precision helpers the FPU does not cover).
ALLOWED_HELPERS = re.compile(
    r"^(__aeabi_(memcpy|memcpy4|memcpy8|memmove|memmove4|memmove8|memset|memset4|memset8|"
    r"memclr|memclr4|memclr8|uidiv|uidivmod|idiv|idivmod|uldivmod|ldivmod|llsl|llsr|lasr|"
    r"lmul|lcmp|ulcmp|f2lz|f2ulz|l2f|ul2f)|__(popcount|clz|ctz|ffs)[sd]i2)$")
ALLOWED_LIBC = {"memcpy", "memmove", "memset", "memcmp", "strlen", "strcmp", "strncmp"}


def classify(sym: str) -> str | None:
    """Reason a referenced external symbol is forbidden in solver code, None if allowed,
    'unknown' if it is neither known-good nor known-bad."""
    if sym in HEAP:
        return "heap allocation"
    if sym in STDIO:
        return "stdio / I/O"
    if sym in PROCESS:
        return "process control / assert"
    if sym in LIBM_DOUBLE:
        return "double-precision libm (use the ...f function)"
    if sym in LIBM_LONG_DOUBLE:
        return "long-double libm"
    if re.match(r"^__aeabi_(d|[iul]*2d|f2d)", sym) or re.search(r"(df|tf)\d?$", sym) \
            and sym.startswith("__"):
        return "software double-precision helper"
    if sym in LIBM_FLOAT or sym in ALLOWED_LIBC or ALLOWED_HELPERS.match(sym):
        return None
    return "unknown"


def nm_members(nm: str, lib: str, *flags: str) -> dict[str, set[str]]:
    """member -> symbols, from `nm -A <flags> lib` lines 'lib:member: [addr] T name'."""
    out: dict[str, set[str]] = {}
    for line in run([nm, "-A", *flags, lib]).splitlines():
        m = re.match(r"^(?:.*?):([^:]+):\s*(?:[0-9a-fA-F]+\s+)?([A-Za-z])\s+(\S+)$", line)
        if m:
            out.setdefault(m.group(1), set()).add(m.group(3))
    return out


def cmd_symbols(args) -> int:
    undefined = nm_members(args.nm, args.lib, "-u")
    defined_by = nm_members(args.nm, args.lib, "--defined-only", "-g")
    members = sorted(set(undefined) | set(defined_by))
    defined = set().union(*defined_by.values()) if defined_by else set()
    bad: list[tuple[str, str, str]] = []
    report: dict[str, list[str]] = {}
    for member in members:
        ext = sorted(undefined.get(member, set()) - defined)
        report[member] = ext
        for sym in ext:
            reason = classify(sym)
            if reason is not None:
                bad.append((member, sym, reason))
    print(f"external references of {args.lib} (library-internal ones omitted):")
    for member in members:
        print(f"  {member:28s} {' '.join(report[member]) or '-'}")
    emit_json(args.json, {"externals": report, "forbidden": bad})
    if bad:
        print("FORBIDDEN references (solver code must not allocate, do I/O, exit, or use "
              "double precision on the single-precision FPU):", file=sys.stderr)
        for member, sym, reason in bad:
            if reason == "unknown":
                reason = "not on the allow-list in fwtool/symbols.py (review, then allow it there)"
            print(f"  {member}: {sym}: {reason}", file=sys.stderr)
        return 1
    print("OK: no heap, stdio, exit/abort/assert, double-precision libm or soft-double helpers")
    return 0
