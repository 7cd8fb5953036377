"""fwtool figures --probe: caller-struct sizes on the target, the guidance's linked cost, and
newlib's against glibc's sinf/cosf/atan2f."""
from __future__ import annotations

import math
import struct

from .common import CheckFailed, run
from .figures_ctx import Ctx, FWTOOL, lines, rel, table


STRUCTS = ("qmpc_f32_flight_command_t", "qmpc_f32_guidance_t", "qmpc_f32_flight_config_t",
           "qmpc_f32_flight_state_t", "qmpc_f32_path_t", "qmpc_f32_axis_limits_t",
           "qmpc_f32_axis_result_t", "qmpc_f32_vtp_t")
ARM_ARCH = ["-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard"]
APP_FLAGS = ["-O2", "-ffp-contract=off", "-std=c99", "-Wall", "-Wextra", "-Werror"]

GUIDANCE_FOOTPRINT_C = r"""/* fwtool figures probe: what qmpc_f32_guidance_init + _update add to an
 * image. */
#include <stdint.h>
#include "qmpc.h"
extern uint32_t _estack;
void Reset_Handler(void);
volatile float fp_words[16];
volatile float fp_out;
qmpc_f32_guidance_t fp_guidance;
void Reset_Handler(void)
{
    qmpc_f32_path_t path;
    qmpc_f32_vtp_t vtp;
    qmpc_f32_real pos[3];
    int k;
    path.kind = (int)fp_words[0];
    for (k = 0; k < 3; ++k) {
        path.origin[k] = fp_words[1 + k];
        path.direction[k] = fp_words[4 + k];
        pos[k] = fp_words[7 + k];
    }
    path.length = fp_words[10];
    path.radius = fp_words[11];
    path.clockwise = (int)fp_words[12];
    path.amplitude = fp_words[13];
    path.wavelength = fp_words[14];
    path.points = 0;
    path.count = 0;
    path.closed = 0;
#ifdef BASELINE
    vtp.cross_track = path.origin[0] + path.direction[1] + path.length + path.radius
                      + path.amplitude + path.wavelength + pos[0] + pos[1] + pos[2]
                      + fp_words[15] + (float)(path.kind + path.clockwise) + fp_guidance.s;
#else
    (void)qmpc_f32_guidance_init(&fp_guidance, &path, pos);
    (void)qmpc_f32_guidance_update(&fp_guidance, &path, pos, fp_words[15], &vtp);
#endif
    fp_out = vtp.cross_track;
    for (;;) {
    }
}
__attribute__((section(".isr_vector"), used))
static void (*const vector_table[2])(void) = {(void (*)(void))(&_estack), Reset_Handler};
"""

LIBM_PROBE_C = r"""/* fwtool figures probe: sinf, cosf, atan2f of the platform libm on N pseudo-random
 * arguments (xorshift32: the same arguments on every IEEE platform). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
static uint32_t rng = 2463534242u;
static float unit(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return (float)(rng >> 8) * 0x1p-24f;
}
static unsigned long bits(float x)
{
    uint32_t u;
    memcpy(&u, &x, sizeof u);
    return (unsigned long)u;
}
int main(int argc, char **argv)
{
    long i, count = argc > 2 ? atol(argv[2]) : 20000;
    FILE *f;
    if (argc < 2 || (f = fopen(argv[1], "w")) == 0) {
        return 1;
    }
    for (i = 0; i < count; ++i) {
        volatile float x = -10.0f + 20.0f * unit();
        volatile float y = -50.0f + 100.0f * unit();
        volatile float z = -50.0f + 100.0f * unit();
        const float s = sinf(x), c = cosf(x), a = atan2f(y, z);
        fprintf(f, "%08lx %08lx %08lx %08lx %08lx %08lx\n", bits(x), bits(y), bits(z), bits(s),
                bits(c), bits(a));
    }
    return fclose(f) != 0;
}
"""


def probe_structs(ctx: Ctx) -> dict:
    src = ctx.work / "sizes.c"
    src.write_text('#include "qmpc.h"\n' + "".join(
        f"char size_{t}[sizeof({t})];\n" for t in STRUCTS))
    obj = ctx.work / "sizes.o"
    run([ctx.bin("gcc"), *ARM_ARCH, *APP_FLAGS, "-I", str(ctx.generated / "include"),
         "-fno-common", "-c", str(src), "-o", str(obj)])
    sizes = {}
    for line in run([ctx.bin("nm"), "-S", str(obj)]).splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[3].startswith("size_"):
            sizes[parts[3][5:]] = int(parts[1], 16)
    return sizes


def probe_guidance(ctx: Ctx) -> dict:
    src = ctx.work / "footprint_guidance.c"
    src.write_text(GUIDANCE_FOOTPRINT_C)
    lib = ctx.need(ctx.arm / "qmpc" / "libqmpc.a", "firmware")
    ld = ctx.firmware / "arm" / "mps2_an386.ld"
    out = {}
    for key, defs in (("elf", []), ("baseline", ["-DBASELINE"])):
        elf = ctx.work / f"footprint_guidance{'_baseline' if defs else ''}.elf"
        run([ctx.bin("gcc"), *ARM_ARCH, *APP_FLAGS, "-ffunction-sections", "-fdata-sections",
             *defs, "-I", str(ctx.generated / "include"), "-nostartfiles", "-nostdlib", "-T",
             str(ld), "-Wl,--gc-sections", "-o", str(elf), str(src), str(lib), "-lm", "-lc",
             "-lgcc"])
        out[key] = elf
    return out


def ulp(a: int, b: int) -> int:
    def ordered(u: int) -> int:
        return (0x80000000 - (u & 0x7FFFFFFF)) if u & 0x80000000 else (0x80000000 + u)
    return abs(ordered(a) - ordered(b))


def f32_bits(x: float) -> int:
    return struct.unpack("<I", struct.pack("<f", x))[0]


def probe_libm(ctx: Ctx) -> dict:
    """Run the libm probe on QEMU (newlib; SIL libm) and on the host (glibc; SIL libm)."""
    src = ctx.work / "libm_probe.c"
    src.write_text(LIBM_PROBE_C)
    startup = ctx.need(ctx.arm / "startup.o", "firmware")
    ld = ctx.firmware / "arm" / "mps2_an386.ld"
    arm_sil = ctx.need(ctx.arm / "sil_libm.o", "firmware")
    host_sil = ctx.need(ctx.build / "host" / "sil_libm.o", "sil")
    N = str(ctx.libm_samples)
    results = {}
    for key, extra in (("newlib", []), ("arm_sil_libm", [str(arm_sil)])):
        elf = ctx.work / f"libm_probe_{key}.elf"
        run([ctx.bin("gcc"), *ARM_ARCH, *APP_FLAGS, "-nostartfiles", "-T", str(ld), "-o",
             str(elf), str(startup), str(src), *extra, "-Wl,--start-group", "-lc", "-lm",
             "-lrdimon", "-lgcc", "-Wl,--end-group"])
        out = f"libm_{key}.txt"
        run([ctx.qemu, "-M", "mps2-an386", "-nographic", "-monitor", "none", "-serial", "none",
             "-semihosting-config", f"enable=on,target=native,arg=probe,arg={out},arg={N}",
             "-kernel", str(elf)], cwd=ctx.work, timeout=600)
        results[key] = lines(ctx.work / out)
    for key, extra in (("glibc", []), ("host_sil_libm", [str(host_sil)])):
        exe = ctx.work / f"libm_probe_{key}"
        run([ctx.host_cc, *APP_FLAGS, "-o", str(exe), str(src), *extra, "-lm"])
        out = f"libm_{key}.txt"
        run([str(exe), out, N], cwd=ctx.work)
        results[key] = lines(ctx.work / out)
    args = [r.split()[:3] for r in results["glibc"]]
    for key, rows in results.items():
        if [r.split()[:3] for r in rows] != args:
            raise CheckFailed(f"libm probe: {key} saw different arguments than glibc")
    ref = []
    for x, y, z in args:
        fx, fy, fz = (struct.unpack("<f", struct.pack("<I", int(w, 16)))[0] for w in (x, y, z))
        ref.append((f32_bits(math.sin(fx)), f32_bits(math.cos(fx)), f32_bits(math.atan2(fy, fz))))
    stats: dict = {}
    for key, rows in results.items():
        vals = [tuple(int(w, 16) for w in r.split()[3:]) for r in rows]
        for j, fn in enumerate(("sinf", "cosf", "atan2f")):
            wrong = [ulp(v[j], r[j]) for v, r in zip(vals, ref) if v[j] != r[j]]
            stats.setdefault(fn, {})[key] = {"not_correctly_rounded": len(wrong),
                                             "max_ulp": max(wrong, default=0)}
        stats.setdefault("_vals", {})[key] = vals
    vals = stats.pop("_vals")
    for j, fn in enumerate(("sinf", "cosf", "atan2f")):
        diff = [ulp(a[j], b[j]) for a, b in zip(vals["newlib"], vals["glibc"]) if a[j] != b[j]]
        stats[fn]["newlib_vs_glibc"] = {"differ": len(diff), "max_ulp": max(diff, default=0)}
        stats[fn]["sil_libm_arm_eq_host"] = all(a[j] == b[j] for a, b in
                                                zip(vals["arm_sil_libm"], vals["host_sil_libm"]))
    stats["samples"] = len(args)
    return stats


def sec_probes(ctx: Ctx, sizes: dict | None, libm: dict | None) -> list[str]:
    out = []
    if sizes:
        out += [f"`{FWTOOL} figures --probe`: `sizeof` on the Cortex-M4F (arm-none-eabi-gcc, "
                f"{rel(ctx.work / 'sizes.c')})", ""]
        out += table(["caller-owned struct", "bytes"], [[f"`{k}`", v] for k, v in sizes.items()])
        out.append("")
    if libm:
        N = libm["samples"]

        def p(k: int) -> str:
            return f"{k} ({100 * k / N:.2f} %)"
        out += [f"`{FWTOOL} figures --probe`: {N:,} pseudo-random arguments, x in [−10, 10] rad "
                "for sinf/cosf, (y, x) in [−50, 50]² for atan2f "
                f"({rel(ctx.work / 'libm_probe.c')}); reference `(float)sin((double)x)` etc. "
                "(Python's math, i.e. glibc's double functions)", ""]
        rows = []
        for fn in ("sinf", "cosf", "atan2f"):
            s = libm[fn]
            rows.append([f"`{fn}`", f"**{p(s['newlib_vs_glibc']['differ'])}**",
                         s["newlib_vs_glibc"]["max_ulp"],
                         f"{p(s['newlib']['not_correctly_rounded'])}, max "
                         f"{s['newlib']['max_ulp']} ulp",
                         f"{p(s['glibc']['not_correctly_rounded'])}, max "
                         f"{s['glibc']['max_ulp']} ulp",
                         f"{p(s['host_sil_libm']['not_correctly_rounded'])}; "
                         + ("same bits on both" if s["sil_libm_arm_eq_host"] else
                            "**differs** M4F/host")])
        out += table(["function", "newlib ≠ glibc", "max ulp apart", "newlib ≠ reference",
                      "glibc ≠ reference", "sil_libm.c ≠ reference (M4F = host?)"], rows,
                     "lrrlll")
    return out


# ------------------------------------------------------------------------------------------
# summary (the first table of figures.md) and main
# ------------------------------------------------------------------------------------------

