"""NLGL guidance: C template (host driver under ASan+UBSan) against an independent
numeric oracle, plus quadmpc.paths validation and CSV loading.

The ORACLE below knows nothing about the C algorithms: every path is a curve
c(u) sampled densely with numpy; nearest points are refined with scipy's bounded
Brent minimiser, sphere crossings with brentq, sine arc length with scipy quad.
It implements the rules of docs/guidance.md.
"""
from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq, minimize_scalar

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from quadmpc import paths as qp  # noqa: E402
from quadmpc.status import Error, GuidanceMode  # noqa: E402

CSRC = REPO / "csrc"
GEN = REPO / "generated"
CDIR = REPO / "tests" / "c"
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wdouble-promotion", "-Wconversion",
          "-Werror"]
SAN = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer",
       "-g", "-O1"]
SAN_ENV = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:halt_on_error=1",
               UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1")

# guidance modes and error codes: read from the binding (never a copy)
INTERSECT, RECOVERING, END, ENCLOSED = (int(GuidanceMode.INTERSECT),
                                        int(GuidanceMode.RECOVERING),
                                        int(GuidanceMode.END), int(GuidanceMode.ENCLOSED))
WINDOW_FACTOR = 3.0
JUMP_NONE, JUMP_REFUSED, JUMP_ACCEPTED = 0, 1, 2     # qmpc_<p>_vtp_t.jump

# test label -> the C error (qmpc_status.h)
ERR = {label: int(Error[name]) for label, name in {
    "NULL": "NULL", "KIND": "PATH_KIND", "NONFINITE": "PATH_NONFINITE", "RANGE": "PATH_RANGE",
    "DIRECTION": "PATH_DIRECTION", "NOT_HORIZONTAL": "PATH_NOT_HORIZONTAL",
    "LENGTH": "PATH_LENGTH", "RADIUS": "PATH_RADIUS", "WAVELENGTH": "PATH_WAVELENGTH",
    "SLOPE": "PATH_SLOPE", "POINTS_NULL": "PATH_POINTS_NULL",
    "TOO_FEW_POINTS": "PATH_TOO_FEW_POINTS", "POSITION": "POSITION", "LOOKAHEAD": "LOOKAHEAD",
    "STATE": "GUIDANCE_STATE", "NUMERIC": "NUMERIC", "EXTENT": "PATH_EXTENT"}.items()}


# =========================================================================== C driver

def guidance_sources(tag: str) -> list[str]:
    """The generated guidance of one precision (path geometry, NLGL) and the status names."""
    src = GEN / "src"
    return sorted(str(p) for p in src.glob(f"qmpc_{tag}_path*.c")) + [
        str(src / f"qmpc_{tag}_guidance.c"), str(src / "qmpc_status.c")]


def _compile(out: Path, tag: str, extra=(), cc="gcc"):
    cmd = [cc, *STRICT, *SAN, *extra, f"-I{GEN / 'include'}", f"-I{GEN / 'src'}",
           f"-DDRV_PREFIX=qmpc_{tag}_", f'-DDRV_HEADER="qmpc_{tag}_guidance.h"',
           str(CDIR / "guidance_driver.c"), *guidance_sources(tag), "-lm", "-o", str(out)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return out


@pytest.fixture(scope="session")
def drivers(tmp_path_factory):
    if shutil.which("gcc") is None:
        pytest.skip("gcc not available")
    d = tmp_path_factory.mktemp("guidance_driver")
    return {tag: _compile(d / f"driver_{tag}", tag) for tag in ("f64", "f32")}


def run_driver(exe, lines):
    r = subprocess.run([str(exe)], input="\n".join(lines) + "\n", capture_output=True, text=True,
                       env=SAN_ENV, timeout=600)
    assert r.returncode == 0 and r.stderr == "", f"rc={r.returncode}\n{r.stderr[-4000:]}"
    return r.stdout.splitlines()


def fmt(x) -> str:
    return repr(float(x))


def path_cmd(fields: dict) -> str:
    head = [fields["kind"], *fields["origin"], *fields["direction"], fields["length"],
            fields["radius"], fields["clockwise"], fields["amplitude"], fields["wavelength"],
            fields["closed"]]
    count = int(fields["count"])
    pts = np.asarray(fields["points"], dtype=np.float64)[: max(count, 0)].ravel()
    return " ".join(["path", *map(fmt, head), str(int(fields["count"])), *map(fmt, pts)])


def init_cmd(pos) -> str:
    return "init " + " ".join(map(fmt, pos))


def update_cmd(pos, L) -> str:
    return "update " + " ".join(map(fmt, pos)) + " " + fmt(L)


def parse_init(line: str) -> dict:
    t = line.split()
    assert t[0] == "init", line
    return dict(rc=int(t[1]), same=int(t[2]), s=float(t[3]), progress=float(t[4]), lap=int(t[5]),
                done=int(t[6]), segment=int(t[7]))


def parse_update(line: str) -> dict:
    t = line.split()
    assert t[0] == "update" and len(t) == 18, line
    return dict(rc=int(t[1]), same=int(t[2]), mode=int(t[3]),
                vtp=np.array(list(map(float, t[4:7]))), nearest=np.array(list(map(float, t[7:10]))),
                cross=float(t[10]), progress=float(t[11]), s=float(t[12]), gprogress=float(t[13]),
                lap=int(t[14]), done=int(t[15]), segment=int(t[16]), jump=int(t[17]))


# =========================================================================== ORACLE

class OPath:
    """Independent numeric model: a curve c(u) over a parameter domain [0, U]."""

    def __init__(self, spec: dict):
        self.kind = spec["kind"]
        self.closed = False
        self.infinite = False
        self.speed = 1.0  # bound on |dc/du|
        if self.kind == "line":
            self.o = np.array(spec["start"], float)
            d = np.array(spec["direction"], float)
            self.d = d / np.linalg.norm(d)
            self.U = float(spec.get("length", math.inf))
            self.infinite = math.isinf(self.U)
        elif self.kind == "circle":
            self.o = np.array(spec["center"], float)
            self.r = float(spec["radius"])
            self.sgn = -1.0 if spec.get("clockwise", False) else 1.0
            self.closed = True
            self.U = 2.0 * math.pi * self.r
        elif self.kind == "sine":
            self.o = np.array(spec["start"], float)
            d = np.array(spec["direction"], float)
            self.d = d / np.linalg.norm(d)
            self.lat = np.array([-self.d[1], self.d[0], 0.0])
            self.A = float(spec["amplitude"])
            self.lam = float(spec["wavelength"])
            self.U = float(spec["length"])
            kA = 2.0 * math.pi / self.lam * self.A
            self._g = lambda t: math.sqrt(1.0 + (kA * math.cos(2.0 * math.pi * t / self.lam)) ** 2)
            self.speed = math.sqrt(1.0 + kA * kA)
            q = [self.lam * i / 4.0 for i in range(1, 4)]
            self.S_wave = quad(self._g, 0.0, self.lam, points=q, epsabs=1e-13, epsrel=1e-13,
                               limit=400)[0]
        elif self.kind == "poly":
            pts = np.array(spec["points"], float)
            self.closed = bool(spec.get("closed", False))
            if self.closed:
                pts = np.vstack([pts, pts[:1]])
            keep = [0] + [i for i in range(1, len(pts)) if np.any(pts[i] != pts[i - 1])]
            self.V = pts[keep]
            self.cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(self.V, axis=0), axis=1))])
            self.U = float(self.cum[-1])
        else:
            raise ValueError(self.kind)

    def c(self, u) -> np.ndarray:
        u = np.atleast_1d(np.asarray(u, float))
        if self.kind == "line":
            return self.o + u[:, None] * self.d
        if self.kind == "circle":
            th = self.sgn * u / self.r
            return np.stack([self.o[0] + self.r * np.cos(th), self.o[1] + self.r * np.sin(th),
                             np.full_like(th, self.o[2])], axis=1)
        if self.kind == "sine":
            y = self.A * np.sin(2.0 * np.pi * u / self.lam)
            return self.o + u[:, None] * self.d + y[:, None] * self.lat
        uu = np.mod(u, self.U) if self.closed else np.clip(u, 0.0, self.U)
        return np.stack([np.interp(uu, self.cum, self.V[:, k]) for k in range(3)], axis=1)

    def point(self, u: float) -> np.ndarray:
        return self.c(np.array([u]))[0]

    def arc(self, u: float) -> float:
        if self.kind != "sine":
            return u
        n = math.floor(u / self.lam)
        rem = u - n * self.lam
        q = [self.lam * i / 4.0 for i in range(1, 4) if self.lam * i / 4.0 < rem]
        return n * self.S_wave + quad(self._g, 0.0, rem, points=q or None, epsabs=1e-13,
                                      epsrel=1e-13, limit=400)[0]

    def vertices(self, a: float, b: float) -> np.ndarray:
        if self.kind != "poly":
            return np.zeros(0)
        c = self.cum
        if self.closed:
            c = np.concatenate([c, c + self.U])
        return c[(c >= a) & (c <= b)]

    def grid(self, a: float, b: float, step: float = 0.004, nmin: int = 2001, nmax: int = 300001):
        n = int(min(max((b - a) / step, nmin), nmax))
        return np.unique(np.concatenate([np.linspace(a, b, n), self.vertices(a, b)]))

    def distance_to_path(self, p) -> float:
        hi = self.U if not self.infinite else max(0.0, float(np.dot(p - self.o, self.d))) + 1.0
        u = o_nearest(self, p, 0.0, hi)
        return float(np.linalg.norm(self.point(u) - p))


def o_nearest(op: OPath, p, a: float, b: float) -> float:
    if not b > a:
        return a
    us = op.grid(a, b)
    d2 = ((op.c(us) - p) ** 2).sum(axis=1)
    # ties go to the earliest point (e.g. s and s + P on a one-lap window)
    i = int(np.nonzero(d2 <= d2.min() + 1e-10 * (1.0 + d2.min()))[0][0])
    best_u, best_f = float(us[i]), float(d2[i])
    lo, hi = us[max(i - 1, 0)], us[min(i + 1, len(us) - 1)]
    if hi > lo:
        # minimise over the offset from the grid point: the bounded Brent tolerance
        # is sqrt(eps) * |x|, so a small variable keeps it at the xatol level
        u_i = float(us[i])
        r = minimize_scalar(lambda du: float(((op.point(u_i + du) - p) ** 2).sum()),
                            bounds=(lo - u_i, hi - u_i), method="bounded",
                            options={"xatol": 1e-13})
        if r.fun < best_f:
            best_u = u_i + float(r.x)
    return best_u


def o_exit(op: OPath, p, L: float, u0: float, u1: float):
    """First u > u0 where |c(u) - p| crosses L outward, or None."""
    us = op.grid(u0, u1)
    D = np.linalg.norm(op.c(us) - p, axis=1)
    F = lambda u: float(np.linalg.norm(op.point(u) - p)) - L  # noqa: E731
    outside = np.nonzero(D > L)[0]
    first = int(outside[0]) if len(outside) else len(us)
    if first == 0:
        return u0
    # steps before `first` whose Lipschitz bound allows a hidden excursion
    h = np.diff(us[:first])
    maybe = np.nonzero(0.5 * (D[:first - 1] + D[1:first] + op.speed * h) > L)[0]
    for j in maybe:
        r = minimize_scalar(lambda u: -F(u), bounds=(us[j], us[j + 1]), method="bounded",
                            options={"xatol": 1e-13})
        if -r.fun > 0:
            return brentq(F, us[j], r.x, xtol=1e-14)
    if first < len(us):
        return brentq(F, us[first - 1], us[first], xtol=1e-14)
    return None


def o_farthest(op: OPath, p, u0: float) -> float:
    us = op.grid(u0, u0 + op.U)
    D = np.linalg.norm(op.c(us) - p, axis=1)
    i = int(np.argmax(D))
    best = float(us[i])
    lo, hi = us[max(i - 1, 0)], us[min(i + 1, len(us) - 1)]
    if op.kind == "circle" and hi > lo:
        r = minimize_scalar(lambda du: -float(np.linalg.norm(op.point(best + du) - p)),
                            bounds=(lo - best, hi - best), method="bounded",
                            options={"xatol": 1e-13})
        if -r.fun > D[i]:
            best = best + float(r.x)
    return best


def o_init(op: OPath, pos) -> dict:
    pos = np.asarray(pos, float)
    if op.infinite:
        u = max(0.0, float(np.dot(pos - op.o, op.d)))
    else:
        u = o_nearest(op, pos, 0.0, op.U)
    if op.closed and u >= op.U:
        u -= op.U
    done = (not op.closed and not op.infinite and u >= op.U - 1e-9)
    return dict(s=u, lap=0, progress=op.arc(u), last=pos, done=done)


def o_update(op: OPath, st: dict, pos, L: float):
    pos = np.asarray(pos, float)
    W = WINDOW_FACTOR * L + float(np.linalg.norm(pos - st["last"]))
    a = st["s"]
    if op.closed:
        b = a + min(W, op.U * (1.0 - 1e-12))  # at most one lap, half-open [s, s + P)
    elif op.infinite:
        b = a + W
    else:
        b = min(a + W, op.U)
    u = o_nearest(op, pos, a, b)
    # jump guard (docs/guidance.md, rule 1): an advance the motion cannot explain, or a large
    # one after a sudden displacement, stands only if the previous position agrees
    moved = float(np.linalg.norm(pos - st["last"]))
    advance = op.arc(u) - op.arc(a)
    jump = JUMP_NONE
    if advance > L + moved or (moved > L and advance > L):
        if np.sum((st["last"] - op.point(u)) ** 2) < np.sum((st["last"] - op.point(a)) ** 2):
            jump = JUMP_ACCEPTED
        else:
            jump, u = JUMP_REFUSED, a
    lap = st["lap"]
    if op.closed and u >= op.U:
        u -= op.U
        lap += 1
    done = st["done"] or (not op.closed and not op.infinite and u >= op.U - 1e-9)
    if done:
        u = op.U
    nearest = op.point(u)
    cross = float(np.linalg.norm(pos - nearest))
    ue = None
    if done:
        mode, vtp = END, op.point(op.U)
    elif cross > L:
        # off-path recovery (rule 4): the path point cross - L ahead of the nearest point
        ahead = cross - L
        if op.closed:
            ue = u + min(ahead, 0.5 * op.U)
            ue = ue - op.U if ue >= op.U else ue
        elif op.infinite:
            ue = u + ahead
        else:
            ue = min(u + ahead, op.U)
        mode, vtp = RECOVERING, op.point(ue)
        ue = None
    else:
        if op.closed:
            u1 = u + op.U
        elif op.infinite:
            u1 = u + cross + 2.0 * L + 1.0
        else:
            u1 = op.U
        ue = o_exit(op, pos, L, u, u1)
        if ue is not None:
            mode, vtp = INTERSECT, op.point(ue)
        elif op.closed:
            ue = o_farthest(op, pos, u)
            mode, vtp = ENCLOSED, op.point(ue)
        else:
            mode, vtp = END, op.point(op.U)
    progress = op.arc(u) + (lap * op.U if op.closed else 0.0)
    progress = max(progress, st["progress"])
    new = dict(s=u, lap=lap, progress=progress, last=pos, done=done)
    return new, dict(mode=mode, vtp=vtp, nearest=nearest, cross=cross, progress=progress, u=u, ue=ue,
                     jump=jump)


def state_from_c(res: dict, pos) -> dict:
    return dict(s=res["s"], lap=res["lap"], progress=res["gprogress"], last=np.asarray(pos, float),
                done=bool(res["done"]))


# =========================================================================== specs

def make_py(spec: dict):
    k = spec["kind"]
    if k == "line":
        return qp.Line(spec["start"], spec["direction"], spec.get("length", math.inf))
    if k == "circle":
        return qp.Circle(spec["center"], spec["radius"], spec.get("clockwise", False))
    if k == "sine":
        return qp.Sine(spec["start"], spec["direction"], spec["amplitude"], spec["wavelength"],
                       spec["length"])
    return qp.Polyline(spec["points"], spec.get("closed", False))


def random_spec(kind: str, rng) -> dict:
    if kind == "line":
        d = np.array([rng.normal(), rng.normal(), 0.3 * rng.normal()])
        length = math.inf if rng.random() < 0.4 else float(rng.uniform(20, 80))
        return dict(kind="line", start=rng.uniform(-20, 20, 3).tolist(), direction=d.tolist(),
                    length=length)
    if kind == "circle":
        return dict(kind="circle", center=rng.uniform(-20, 20, 3).tolist(),
                    radius=float(rng.uniform(5, 30)), clockwise=bool(rng.random() < 0.5))
    if kind == "sine":
        a = rng.uniform(0, 2 * math.pi)
        return dict(kind="sine", start=rng.uniform(-20, 20, 3).tolist(),
                    direction=[math.cos(a), math.sin(a), 0.0], amplitude=float(rng.uniform(0.5, 8)),
                    wavelength=float(rng.uniform(10, 40)), length=float(rng.uniform(40, 150)))
    n = int(rng.integers(4, 10))
    pts = np.column_stack([rng.uniform(-40, 40, n), rng.uniform(-40, 40, n), rng.uniform(0, 20, n)])
    pts = pts.tolist()
    if rng.random() < 0.5:  # duplicate consecutive point
        i = int(rng.integers(0, n))
        pts.insert(i, list(pts[i]))
    return dict(kind="poly", points=pts, closed=bool(rng.random() < 0.5))


def random_positions(op: OPath, rng, n: int):
    out = []
    span = op.U if not op.infinite else 80.0
    for _ in range(n):
        L = float(rng.uniform(1.0, 15.0))
        u = float(rng.uniform(-0.1 * span, 1.1 * span)) if not op.closed else float(rng.uniform(0, span))
        base = op.point(min(max(u, 0.0), op.U) if not op.closed else u)
        off = rng.normal(size=3)
        off *= rng.uniform(0.0, 1.6 * L) / np.linalg.norm(off)
        out.append((base + off, L))
    return out


def assert_matches_oracle(c: dict, o: dict, L: float, where: str, tol: float = 1e-6):
    assert c["rc"] == 0, where
    assert c["mode"] == o["mode"], f"{where}: mode C={c['mode']} oracle={o['mode']}"
    if "jump" in c and "jump" in o:
        assert c["jump"] == o["jump"], f"{where}: jump C={c['jump']} oracle={o['jump']}"
    np.testing.assert_allclose(c["nearest"], o["nearest"], atol=tol * 10, err_msg=where)
    np.testing.assert_allclose(c["cross"], o["cross"], atol=tol * 10, err_msg=where)
    np.testing.assert_allclose(c["vtp"], o["vtp"], atol=tol * 10, err_msg=where)
    np.testing.assert_allclose(c["progress"], o["progress"], atol=tol * 10, rtol=1e-9, err_msg=where)


# =========================================================================== build / conventions

@pytest.mark.parametrize("cc", ["gcc", "clang"])
@pytest.mark.parametrize("tag", ["f64", "f32"])
def test_generated_guidance_compiles_strict(cc, tag, tmp_path):
    if shutil.which(cc) is None:
        pytest.skip(f"{cc} not available")
    for src in guidance_sources(tag):
        obj = tmp_path / (Path(src).stem + ".o")
        r = subprocess.run([cc, *STRICT, "-O2", f"-I{GEN / 'include'}", f"-I{GEN / 'src'}", "-c",
                            src, "-o", str(obj)], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        nm = shutil.which("nm")
        if not nm:
            continue
        for line in subprocess.run([nm, str(obj)], capture_output=True, text=True).stdout.split("\n"):
            parts = line.split()
            if len(parts) == 3 and parts[1] in "TDBRC":
                assert parts[2].startswith(("qmpc_f32_", "qmpc_f64_", "qmpc_status", "qmpc_error",
                                            "qmpc_guidance_mode")), f"exported symbol {parts[2]}"
            if len(parts) == 3:
                assert parts[1] not in "DdBb", f"mutable global data {parts[2]}"


def test_library_naming_conventions():
    """csrc/: every name carries its placeholder prefix (qmpc_p_ precision, qmpc_x_ instance,
    qmpc_ drop), and no file allocates, prints or jumps."""
    files = sorted(CSRC.glob("include/*.h")) + sorted(CSRC.glob("src/*.[ch]"))
    assert len(files) > 15
    for path in files:
        text = path.read_text()
        assert text.startswith("/* quadmpc: "), path.name
        assert "template" not in text.splitlines()[0], path.name
        code = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
        code = re.sub(r'"[^"\n]*"', '""', code)
        if path.suffix == ".h":          # a header's macros reach every includer
            for macro in re.findall(r"#\s*(?:define|ifndef)\s+(\w+)", code):
                assert macro.startswith("QMPC_"), (path.name, macro)
        for banned in ("malloc", "calloc", "realloc", "free(", "printf", "stdio.h", "goto"):
            assert banned not in code, (path.name, banned)
        level = "QMPC_X_" if path.name.startswith("qmpc_x_") else \
            "QMPC_P_" if path.name.startswith("qmpc_p_") else "QMPC_"
        for body in re.findall(r"enum\s*\{(.*?)\}", code, flags=re.S):
            for const in re.findall(r"(\w+)\s*=", body):
                assert const.startswith("QMPC_"), const
        for tname in re.findall(r"typedef\s+(?:struct|enum)\s*\{.*?\}\s*(\w+)\s*;", code,
                                flags=re.S):
            if path.suffix == ".h":       # a .c file's own types are its business
                assert tname.startswith(level.lower()) or tname.startswith("qmpc_p_"), \
                    (path.name, tname)
        for m in re.finditer(r"^(?!static)(?:const\s+)?[a-z_]\w*\s+\**\s*(\w+)\s*\(", code,
                             flags=re.M):
            assert m.group(1).startswith("qmpc_"), (path.name, m.group(1))


def test_c_fields_mirror_struct():
    h = re.sub(r"/\*.*?\*/", "", (CSRC / "include" / "qmpc_p_path.h").read_text(), flags=re.S)
    body = re.search(r"typedef struct \{(.*?)\}\s*qmpc_p_path_t;", h, flags=re.S).group(1)
    names = []
    for decl in body.split(";"):
        decl = decl.strip()
        if decl:
            m = re.search(r"\(\s*\*\s*(\w+)\s*\)|(\w+)\s*(?:\[\d+\])?\s*$", decl)
            names.append(m.group(1) or m.group(2))
    for p in (qp.Line([0, 0, 0], [1, 0, 0]), qp.Circle([0, 0, 0], 3),
              qp.Sine([0, 0, 0], [1, 0, 0], 1, 10, 50), qp.Polyline([[0, 0, 0], [1, 0, 0]])):
        assert list(p.c_fields().keys()) == names


def test_both_precisions_link_together(tmp_path):
    """The two precisions' guidance (one renamed copy each) link into one program."""
    if shutil.which("gcc") is None:
        pytest.skip("gcc not available")
    (tmp_path / "main.c").write_text(r'''
#include <stdio.h>
#include "qmpc_f32_guidance.h"
#include "qmpc_f64_guidance.h"
int main(void) {
    qmpc_f32_path_t p32 = {0}; qmpc_f64_path_t p64 = {0};
    qmpc_f32_guidance_t g32; qmpc_f64_guidance_t g64; qmpc_f32_vtp_t o32; qmpc_f64_vtp_t o64;
    float x32[3] = {12.0f, 1.0f, 0.0f}; double x64[3] = {12.0, 1.0, 0.0};
    p32.kind = QMPC_PATH_CIRCLE; p32.radius = 10.0f;
    p64.kind = QMPC_PATH_CIRCLE; p64.radius = 10.0;
    if (qmpc_f32_guidance_init(&g32, &p32, x32) || qmpc_f64_guidance_init(&g64, &p64, x64)) return 1;
    if (qmpc_f32_guidance_update(&g32, &p32, x32, 4.0f, &o32)) return 2;
    if (qmpc_f64_guidance_update(&g64, &p64, x64, 4.0, &o64)) return 3;
    printf("%.9g %.9g %.17g %.17g\n", (double)o32.vtp[0], (double)o32.vtp[1], o64.vtp[0], o64.vtp[1]);
    return 0;
}
''')
    exe = tmp_path / "two"
    r = subprocess.run(["gcc", *STRICT, f"-I{GEN / 'include'}", f"-I{GEN / 'src'}",
                        str(tmp_path / "main.c"), *guidance_sources("f32"),
                        *[s for s in guidance_sources("f64") if "status" not in s],
                        "-lm", "-o", str(exe)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    out = subprocess.run([str(exe)], capture_output=True, text=True)
    assert out.returncode == 0
    v = list(map(float, out.stdout.split()))
    np.testing.assert_allclose(v[:2], v[2:], rtol=1e-5)
    assert abs(math.hypot(v[2] - 12.0, v[3] - 1.0) - 4.0) < 1e-9


# =========================================================================== path check

def _fields(kind, **kw):
    f = dict(kind=kind, origin=[0.0, 0.0, 0.0], direction=[1.0, 0.0, 0.0], length=10.0,
             radius=5.0, clockwise=0, amplitude=1.0, wavelength=10.0,
             points=np.zeros((0, 3)), count=0, closed=0)
    f.update(kw)
    if "points" in kw and "count" not in kw:
        f["count"] = len(kw["points"])
    return f


BAD_PATHS = [
    ("kind", _fields(7), "KIND"),
    ("kind0", _fields(0), "KIND"),
    ("line origin nan", _fields(1, origin=[math.nan, 0, 0]), "NONFINITE"),
    ("line origin inf", _fields(1, origin=[0, math.inf, 0]), "NONFINITE"),
    ("line origin far", _fields(1, origin=[2e6, 0, 0]), "RANGE"),
    ("line zero dir", _fields(1, direction=[0, 0, 0]), "DIRECTION"),
    ("line dir nan", _fields(1, direction=[math.nan, 1, 0]), "NONFINITE"),
    ("line length 0", _fields(1, length=0.0), "LENGTH"),
    ("line length <0", _fields(1, length=-3.0), "LENGTH"),
    ("line length -inf", _fields(1, length=-math.inf), "LENGTH"),
    ("line length nan", _fields(1, length=math.nan), "NONFINITE"),
    ("line length tiny", _fields(1, length=1e-5), "RANGE"),
    ("circle r 0", _fields(2, radius=0.0), "RADIUS"),
    ("circle r <0", _fields(2, radius=-1.0), "RADIUS"),
    ("circle r nan", _fields(2, radius=math.nan), "NONFINITE"),
    ("circle r inf", _fields(2, radius=math.inf), "NONFINITE"),
    ("circle r huge", _fields(2, radius=5e6), "RANGE"),
    ("circle center nan", _fields(2, origin=[0, 0, math.nan]), "NONFINITE"),
    ("sine zero dir", _fields(3, direction=[0, 0, 0]), "DIRECTION"),
    ("sine vertical dir", _fields(3, direction=[0, 0, 1]), "NOT_HORIZONTAL"),
    ("sine climbing dir", _fields(3, direction=[1, 0, 0.1]), "NOT_HORIZONTAL"),
    ("sine lambda 0", _fields(3, wavelength=0.0), "WAVELENGTH"),
    ("sine lambda <0", _fields(3, wavelength=-2.0), "WAVELENGTH"),
    ("sine lambda nan", _fields(3, wavelength=math.nan), "NONFINITE"),
    ("sine amplitude inf", _fields(3, amplitude=math.inf), "NONFINITE"),
    ("sine amplitude nan", _fields(3, amplitude=math.nan), "NONFINITE"),
    ("sine length inf", _fields(3, length=math.inf), "NONFINITE"),
    ("sine length 0", _fields(3, length=0.0), "LENGTH"),
    ("sine slope", _fields(3, amplitude=40.0, wavelength=10.0), "SLOPE"),
    ("poly one point", _fields(4, points=np.zeros((1, 3))), "TOO_FEW_POINTS"),
    ("poly zero count", _fields(4, points=np.zeros((3, 3)), count=0), "TOO_FEW_POINTS"),
    ("poly negative count", _fields(4, points=np.zeros((3, 3)), count=-4), "TOO_FEW_POINTS"),
    ("poly all equal", _fields(4, points=np.ones((5, 3))), "TOO_FEW_POINTS"),
    ("poly all equal closed", _fields(4, points=np.ones((5, 3)), closed=1), "TOO_FEW_POINTS"),
    ("poly nan", _fields(4, points=np.array([[0, 0, 0], [1, math.nan, 0]])), "NONFINITE"),
    ("poly far", _fields(4, points=np.array([[0, 0, 0], [1, 0, 3e6]])), "RANGE"),
    ("poly too short", _fields(4, points=np.array([[0, 0, 0], [1e-4, 0, 0]])), "RANGE"),
]


def test_path_check_codes(drivers):
    lines = []
    for _, f, _ in BAD_PATHS:
        lines += [path_cmd(f), "check"]
    lines += [path_cmd(_fields(4, points=np.array([[0, 0, 0], [1, 0, 0], [1, 0, 0]]))), "nullpoints",
              "check"]
    good = [_fields(1), _fields(1, length=math.inf), _fields(2), _fields(3), _fields(3, amplitude=0.0),
            _fields(3, amplitude=-2.0),
            _fields(4, points=np.array([[0, 0, 0], [0, 0, 0], [1, 0, 0]])),
            _fields(4, points=np.array([[0, 0, 0], [1, 0, 0], [0, 0, 0]]), closed=1)]
    for f in good:
        lines += [path_cmd(f), "check"]
    out = run_driver(drivers["f64"], lines)
    for (label, _, want), line in zip(BAD_PATHS, out):
        _, code, name = line.split()
        assert int(code) == ERR[want], f"{label}: got {line}"
        assert name.endswith(want), label
    assert out[len(BAD_PATHS)].split()[1] == str(ERR["POINTS_NULL"])
    for line in out[len(BAD_PATHS) + 1:]:
        assert line == "check 0 OK"


def test_error_names_distinct(drivers):
    codes = [int(e) for e in Error]
    n = len(codes)
    out = run_driver(drivers["f64"], [f"name {c}" for c in codes + [-1, max(codes) + 1]])
    names = [line.split()[2] for line in out]
    assert len(set(names[:n])) == n
    assert names[-1] == names[-2] == "unknown"
    for code, name in zip(codes, names):
        assert name == Error(code).name


# =========================================================================== geometry vs oracle

KINDS = ["line", "circle", "sine", "poly"]


@pytest.mark.parametrize("kind", KINDS)
def test_geometry_matches_oracle(drivers, kind):
    rng = np.random.default_rng(1000 + KINDS.index(kind))
    n_modes = {INTERSECT: 0, RECOVERING: 0, END: 0, ENCLOSED: 0}
    for ipath in range(5):
        spec = random_spec(kind, rng)
        py = make_py(spec)
        op = OPath(spec)
        cases = random_positions(op, rng, 30)
        lines = [path_cmd(py.c_fields())]
        for pos, L in cases:
            lines += [init_cmd(pos), update_cmd(pos, L)]
        out = run_driver(drivers["f64"], lines)
        for k, (pos, L) in enumerate(cases):
            where = f"{kind} path {ipath} case {k} pos={pos.tolist()} L={L} spec={spec}"
            ci, cu = parse_init(out[2 * k]), parse_update(out[2 * k + 1])
            assert ci["rc"] == 0 and cu["rc"] == 0, where
            oi = o_init(op, pos)
            np.testing.assert_allclose(ci["progress"], oi["progress"], atol=1e-6, err_msg=where)
            _, o = o_update(op, state_from_c({**ci, "gprogress": ci["progress"]}, pos), pos, L)
            assert_matches_oracle(cu, o, L, where)
            n_modes[cu["mode"]] += 1
            # geometric properties, independent of the oracle's choices
            assert cu["cross"] == pytest.approx(np.linalg.norm(pos - cu["nearest"]), abs=1e-9)
            assert op.distance_to_path(cu["vtp"]) < 1e-6, where
            assert op.distance_to_path(cu["nearest"]) < 1e-6, where
            if cu["mode"] == INTERSECT:
                assert np.linalg.norm(cu["vtp"] - pos) == pytest.approx(L, abs=1e-7), where
                assert o["ue"] >= o["u"] - 1e-12, where  # VTP ahead of progress
                assert cu["cross"] <= L + 1e-12
            elif cu["mode"] == RECOVERING:
                assert cu["cross"] > L
                np.testing.assert_allclose(o["vtp"], cu["vtp"], atol=1e-6, err_msg=where)
            assert cu["progress"] >= ci["progress"]
    assert n_modes[INTERSECT] > 20
    assert n_modes[RECOVERING] > 3


# =========================================================================== sequences

def wiggle_positions(op: OPath, rng, n: int, L: float):
    """Positions moving forward along the path with back-and-forth wiggles."""
    span = op.U if not op.infinite else 150.0
    t, out = 0.05 * span, []
    lateral = np.zeros(3)
    for k in range(n):
        t += span / n * (1.0 + 1.8 * math.sin(0.35 * k))  # negative steps: flying back
        lateral = 0.8 * lateral + rng.normal(scale=0.3 * L, size=3)
        tt = t if op.closed else min(max(t, 0.0), op.U if not op.infinite else 1e9)
        out.append(op.point(tt) + lateral)
    return out


@pytest.mark.parametrize("kind", KINDS)
def test_monotonic_progress_wiggle_sequence(drivers, kind):
    rng = np.random.default_rng(2000 + KINDS.index(kind))
    for ipath in range(3):
        spec = random_spec(kind, rng)
        py, op = make_py(spec), OPath(spec)
        L = float(rng.uniform(3, 8))
        seq = wiggle_positions(op, rng, 120, L)
        lines = [path_cmd(py.c_fields()), init_cmd(seq[0])] + [update_cmd(p, L) for p in seq]
        out = run_driver(drivers["f64"], lines)
        prev = parse_init(out[0])
        prev["gprogress"] = prev["progress"]
        prev_pos = seq[0]
        last_progress = prev["progress"]
        for k, (pos, line) in enumerate(zip(seq, out[1:])):
            cu = parse_update(line)
            where = f"{kind} path {ipath} step {k} spec={spec}"
            _, o = o_update(op, state_from_c(prev, prev_pos), pos, L)
            assert_matches_oracle(cu, o, L, where)
            assert cu["progress"] >= last_progress, where
            last_progress = cu["progress"]
            prev, prev_pos = cu, pos
        assert last_progress > 0.3 * (op.U if not op.infinite else 150.0)


def test_progress_never_moves_back_when_flying_backwards(drivers):
    spec = dict(kind="line", start=[0, 0, 0], direction=[1, 0, 0], length=100.0)
    seq = [np.array([x, 1.0, 0.0]) for x in list(np.linspace(0, 50, 26)) + list(np.linspace(50, 0, 26))]
    out = run_driver(drivers["f64"], [path_cmd(make_py(spec).c_fields()), init_cmd(seq[0])]
                     + [update_cmd(p, 4.0) for p in seq])
    prog = [parse_update(line)["progress"] for line in out[1:]]
    assert all(b >= a for a, b in zip(prog, prog[1:]))
    assert prog[25] == pytest.approx(50.0)
    assert prog[-1] == pytest.approx(50.0)  # flew back 50 m: progress held
    last = parse_update(out[-1])
    assert last["mode"] == RECOVERING and last["cross"] == pytest.approx(math.hypot(50, 1))


@pytest.mark.parametrize("clockwise", [False, True])
def test_circle_loops_progress_grows(drivers, clockwise):
    r, L = 12.0, 5.0
    spec = dict(kind="circle", center=[3.0, -2.0, 10.0], radius=r, clockwise=clockwise)
    sgn = -1.0 if clockwise else 1.0
    angles = 0.1 + np.linspace(0.0, 3.5 * 2 * math.pi, 200)
    seq = [np.array([3.0 + (r + 0.7 * math.sin(5 * a)) * math.cos(sgn * a),
                     -2.0 + (r + 0.7 * math.sin(5 * a)) * math.sin(sgn * a), 10.3]) for a in angles]
    out = run_driver(drivers["f64"], [path_cmd(make_py(spec).c_fields()), init_cmd(seq[0])]
                     + [update_cmd(p, L) for p in seq])
    res = [parse_update(line) for line in out[1:]]
    prog = np.array([c["progress"] for c in res])
    assert np.all(np.diff(prog) >= 0)
    assert prog[-1] == pytest.approx(r * angles[-1], rel=2e-3)
    assert res[-1]["lap"] == 3
    assert all(c["mode"] == INTERSECT for c in res)
    for c, p in zip(res, seq):
        assert np.linalg.norm(c["vtp"] - p) == pytest.approx(L, abs=1e-9)
        # VTP ahead in the direction of travel
        rel_v = c["vtp"][:2] - np.array([3.0, -2.0])
        rel_n = c["nearest"][:2] - np.array([3.0, -2.0])
        assert sgn * (rel_n[0] * rel_v[1] - rel_n[1] * rel_v[0]) > 0


def test_closed_polyline_loops(drivers):
    sq = [[0, 0, 0], [20, 0, 0], [20, 20, 5], [0, 20, 5]]
    spec = dict(kind="poly", points=sq, closed=True)
    op = OPath(spec)
    seq = [op.point(t) + np.array([0.0, 0.0, 0.5]) for t in np.linspace(1.0, 3 * op.U + 10, 240)]
    out = run_driver(drivers["f64"], [path_cmd(make_py(spec).c_fields()), init_cmd(seq[0])]
                     + [update_cmd(p, 4.0) for p in seq])
    res = [parse_update(line) for line in out[1:]]
    assert res[-1]["lap"] == 3
    assert res[-1]["progress"] == pytest.approx(3 * op.U + 10, abs=0.6)
    assert all(b["progress"] >= a["progress"] for a, b in zip(res, res[1:]))


def test_circle_enclosed_when_L_exceeds_circle(drivers):
    spec = dict(kind="circle", center=[0, 0, 0], radius=5.0)
    pos = np.array([1.0, 0.5, 0.0])
    out = run_driver(drivers["f64"], [path_cmd(make_py(spec).c_fields()), init_cmd(pos),
                                      update_cmd(pos, 30.0)])
    c = parse_update(out[1])
    assert c["mode"] == ENCLOSED
    far = -5.0 * pos / np.linalg.norm(pos)
    np.testing.assert_allclose(c["vtp"], far, atol=1e-9)


def test_recovery_heads_back_and_forward(drivers):
    """Beyond L (rule 4) the VTP is the path point cross_track - L ahead of the nearest point:
    the vehicle heads back to the path and along it, never straight at the nearest point."""
    spec = dict(kind="line", start=[0, 0, 0], direction=[0, 1, 0], length=100.0)
    out = run_driver(drivers["f64"], [path_cmd(make_py(spec).c_fields()), init_cmd([30, 40, 2]),
                                      update_cmd([30, 40, 2], 10.0), update_cmd([8, 41, 0], 10.0)])
    c = parse_update(out[1])
    d = math.hypot(30, 2)
    assert c["mode"] == RECOVERING
    np.testing.assert_allclose(c["nearest"], [0, 40, 0], atol=1e-12)
    np.testing.assert_allclose(c["vtp"], [0, 40 + d - 10.0, 0], atol=1e-12)
    assert c["cross"] == pytest.approx(d)
    c2 = parse_update(out[2])
    assert c2["mode"] == INTERSECT
    np.testing.assert_allclose(c2["vtp"], [0, 41 + 6, 0], atol=1e-12)


RECOVERY_PATHS = {
    "line": dict(kind="line", start=[0, 0, 2], direction=[1, 0, 0], length=200.0),
    "circle": dict(kind="circle", center=[0, 0, 2], radius=20.0),
    "poly": dict(kind="poly", points=[[0, 0, 2], [40, 0, 2], [40, 40, 2], [80, 40, 2]],
                 closed=False),
    "sine": dict(kind="sine", start=[0, 0, 2], direction=[1, 0, 0], amplitude=3.0,
                 wavelength=40.0, length=200.0),
}


@pytest.mark.parametrize("kind", sorted(RECOVERY_PATHS))
def test_recovery_from_3L_progresses_and_captures(drivers, kind):
    """A kinematic vehicle 3 L off the path that moves a fixed step toward the VTP every call:
    RECOVERING while beyond L, progress rising on every call from the first, then captured
    (INTERSECT) and never RECOVERING again; every call matches the oracle."""
    spec, L, step = RECOVERY_PATHS[kind], 2.0, 0.25
    py, op = make_py(spec), OPath(spec)
    start = op.point(5.0)
    normal = np.array([0.0, -1.0, 0.0]) if kind != "circle" else np.array([1.0, 0.0, 0.0])
    pos = start + 3.0 * L * normal
    st = o_init(op, pos)
    lines = [path_cmd(py.c_fields()), init_cmd(pos)]
    seq, prog, modes = [pos], [st["progress"]], []
    for _ in range(120):
        st, o = o_update(op, st, pos, L)
        prog.append(o["progress"])
        modes.append(o["mode"])
        d = o["vtp"] - pos
        pos = pos + step * d / max(np.linalg.norm(d), 1e-12)
        seq.append(pos)
    out = run_driver(drivers["f64"], lines + [update_cmd(p, L) for p in seq[:-1]])
    prev = parse_init(out[0])
    prev["gprogress"] = prev["progress"]
    cp = [prev["progress"]]
    for k, (p, line) in enumerate(zip(seq[:-1], out[1:])):
        cu = parse_update(line)
        _, o = o_update(op, state_from_c(prev, seq[k - 1] if k else seq[0]), p, L)
        assert_matches_oracle(cu, o, L, f"{kind} call {k}")
        cp.append(cu["progress"])
        prev = cu
    modes = np.array(modes)
    assert modes[0] == RECOVERING
    captured = int(np.flatnonzero(modes == INTERSECT)[0])
    assert np.all(modes[:captured] == RECOVERING) and not np.any(modes[captured:] == RECOVERING)
    assert captured * step < 3.0 * L * 1.6, captured          # heads back, not only forward
    assert np.all(np.diff(cp[1:captured + 1]) > 0), np.diff(cp[:captured + 1])
    assert np.all(np.diff(cp) >= 0)


@pytest.mark.parametrize("spec,end", [
    (dict(kind="line", start=[1, 2, 3], direction=[3, 4, 0], length=10.0), [7, 10, 3]),
    (dict(kind="sine", start=[0, 0, 1], direction=[0, 1, 0], amplitude=2.0, wavelength=8.0,
          length=20.0), [0, 20, 1]),
    (dict(kind="poly", points=[[0, 0, 0], [10, 0, 0], [10, 0, 0], [10, 10, 5]], closed=False),
     [10, 10, 5]),
])
def test_open_path_end_mode(drivers, spec, end):
    op = OPath(spec)
    end = np.array(end, float)
    np.testing.assert_allclose(op.point(op.U), end, atol=1e-12)
    near_end = op.point(op.U - 2.0) + np.array([0, 0, 0.2])
    beyond = end + (end - op.point(op.U - 1.0)) * 5.0
    # beyond is reached in one sudden displacement: the jump guard may hold progress for that
    # sample (a glitch); the second sample there confirms it (docs/guidance.md, rule 1)
    lines = [path_cmd(make_py(spec).c_fields()), init_cmd(near_end), update_cmd(near_end, 1.0),
             update_cmd(near_end, 6.0), update_cmd(beyond, 2.0), update_cmd(beyond, 2.0),
             update_cmd(near_end, 2.0)]
    out = run_driver(drivers["f64"], lines)
    c1, c2, c3a, c3, c4 = (parse_update(line) for line in out[1:])
    assert c3a["jump"] in (JUMP_NONE, JUMP_REFUSED)
    assert (c3a["done"] == 1) == (c3a["jump"] == JUMP_NONE)
    assert c1["mode"] == INTERSECT and c1["done"] == 0
    assert c2["mode"] == END and c2["done"] == 0  # crossing would lie past the end
    np.testing.assert_allclose(c2["vtp"], end, atol=1e-9)
    assert c3["mode"] == END and c3["done"] == 1  # flew past the end
    np.testing.assert_allclose(c3["vtp"], end, atol=1e-9)
    np.testing.assert_allclose(c3["nearest"], end, atol=1e-9)
    assert c3["progress"] == pytest.approx(OPath(spec).arc(op.U), abs=1e-9)
    assert c4["mode"] == END and c4["done"] == 1  # latched: hover at the end
    np.testing.assert_allclose(c4["vtp"], end, atol=1e-9)


def test_polyline_duplicates_equivalent(drivers):
    rng = np.random.default_rng(7)
    base = [[0, 0, 0], [15, 0, 2], [15, 12, 4], [-5, 20, 4], [-10, 5, 0]]
    dup = [base[0], base[0], base[1], base[2], base[2], base[2], base[3], base[4], base[4]]
    for closed in (False, True):
        seq = wiggle_positions(OPath(dict(kind="poly", points=base, closed=closed)), rng, 80, 4.0)
        results = []
        for pts in (base, dup):
            spec = dict(kind="poly", points=pts, closed=closed)
            out = run_driver(drivers["f64"], [path_cmd(make_py(spec).c_fields()), init_cmd(seq[0])]
                             + [update_cmd(p, 4.0) for p in seq])
            results.append([parse_update(line) for line in out[1:]])
        for a, b in zip(*results):
            assert a["mode"] == b["mode"]
            np.testing.assert_allclose(a["vtp"], b["vtp"], atol=1e-12)
            np.testing.assert_allclose(a["progress"], b["progress"], atol=1e-12)
    # closed polyline whose last point repeats the first
    sq = [[0, 0, 0], [10, 0, 0], [10, 10, 0], [0, 10, 0]]
    outs = []
    for pts in (sq, sq + [sq[0]]):
        spec = dict(kind="poly", points=pts, closed=True)
        out = run_driver(drivers["f64"], [path_cmd(make_py(spec).c_fields()), init_cmd([1, -1, 0])]
                         + [update_cmd([x, -1, 0], 3.0) for x in np.linspace(1, 12, 12)])
        outs.append([parse_update(line) for line in out[1:]])
    for a, b in zip(*outs):
        np.testing.assert_allclose(a["vtp"], b["vtp"], atol=1e-12)


def test_climbing_polyline_3d(drivers):
    spec = dict(kind="poly", points=[[0, 0, 0], [10, 0, 10], [20, 0, 10], [30, 0, 30]])
    op = OPath(spec)
    rng = np.random.default_rng(3)
    seq = [op.point(t) + rng.normal(scale=0.5, size=3) for t in np.linspace(0, op.U - 9, 60)]
    out = run_driver(drivers["f64"], [path_cmd(make_py(spec).c_fields()), init_cmd(seq[0])]
                     + [update_cmd(p, 5.0) for p in seq])
    prev = parse_init(out[0])
    prev["gprogress"] = prev["progress"]
    prev_pos = seq[0]
    for pos, line in zip(seq, out[1:]):
        c = parse_update(line)
        _, o = o_update(op, state_from_c(prev, prev_pos), pos, 5.0)
        assert_matches_oracle(c, o, 5.0, "climb")
        assert c["mode"] == INTERSECT
        assert np.linalg.norm(c["vtp"] - pos) == pytest.approx(5.0, abs=1e-9)
        prev, prev_pos = c, pos


# =========================================================================== invalid inputs

def test_invalid_inputs_leave_state_untouched(drivers):
    circle = path_cmd(_fields(2, radius=10.0))
    bad_circle = path_cmd(_fields(2, radius=0.0))
    line = path_cmd(_fields(1))
    for exe in drivers.values():
        lines = [circle, init_cmd([11, 0, 0]), update_cmd([11, 1, 0], 3.0)]
        bad_updates = [
            ([math.nan, 0, 0], 3.0, "POSITION"), ([0, math.inf, 0], 3.0, "POSITION"),
            ([0, 0, -math.inf], 3.0, "POSITION"), ([2e6, 0, 0], 3.0, "POSITION"),
            ([11, 1, 0], 0.0, "LOOKAHEAD"), ([11, 1, 0], -1.0, "LOOKAHEAD"),
            ([11, 1, 0], math.nan, "LOOKAHEAD"), ([11, 1, 0], math.inf, "LOOKAHEAD"),
            ([11, 1, 0], 1e-6, "LOOKAHEAD"), ([11, 1, 0], 5e6, "LOOKAHEAD"),
        ]
        for pos, L, _ in bad_updates:
            lines.append(update_cmd(pos, L))
        lines += [bad_circle, update_cmd([11, 1, 0], 3.0),  # invalid path
                  line, update_cmd([11, 1, 0], 3.0),        # path kind differs from state
                  circle, update_cmd([11, 2, 0], 3.0),      # still works after the errors
                  bad_circle, init_cmd([1, 2, 3]), circle, init_cmd([math.nan, 0, 0]),
                  "nulls 11 2 0 3",
                  "garble", update_cmd([11, 2, 0], 3.0)]
        out = run_driver(exe, lines)
        first = parse_update(out[1])
        assert first["rc"] == 0
        k = 2
        for pos, L, want in bad_updates:
            c = parse_update(out[k])
            assert c["rc"] == ERR[want] and c["same"] == 1, (pos, L, out[k])
            k += 1
        c = parse_update(out[k]); assert c["rc"] == ERR["RADIUS"] and c["same"] == 1
        c = parse_update(out[k + 1]); assert c["rc"] == ERR["STATE"] and c["same"] == 1
        c = parse_update(out[k + 2]); assert c["rc"] == 0 and c["progress"] >= first["progress"]
        ci = parse_init(out[k + 3]); assert ci["rc"] == ERR["RADIUS"] and ci["same"] == 1
        ci = parse_init(out[k + 4]); assert ci["rc"] == ERR["POSITION"] and ci["same"] == 1
        nulls = out[k + 5].split()
        assert nulls[1:9] == [str(ERR["NULL"])] * 8 and nulls[9] == "1"
        c = parse_update(out[k + 6]); assert c["rc"] == ERR["STATE"] and c["same"] == 1


def test_fuzz_never_nan(drivers):
    """Random (also extreme) finite inputs: success => finite outputs; else known codes."""
    rng = np.random.default_rng(11)
    codes = set(ERR.values()) | {0}
    for exe in drivers.values():
        lines = []
        for _ in range(60):
            kind = int(rng.integers(1, 5))
            scale = 10.0 ** rng.uniform(-3, 6)
            f = _fields(kind, origin=(rng.normal(size=3) * scale).tolist(),
                        direction=rng.normal(size=3).tolist(),
                        length=float(10 ** rng.uniform(-3.5, 6.2)),
                        radius=float(10 ** rng.uniform(-3.5, 6.2)), clockwise=int(rng.integers(0, 2)),
                        amplitude=float(rng.normal() * scale), wavelength=float(10 ** rng.uniform(-3, 6.2)))
            if kind == 3:
                f["direction"][2] = 0.0
            if kind == 4:
                n = int(rng.integers(2, 8))
                pts = rng.normal(size=(n, 3)) * scale
                pts[rng.random(n) < 0.3] = pts[0]
                f.update(points=pts, count=n, closed=int(rng.integers(0, 2)))
            lines += [path_cmd(f), init_cmd(rng.normal(size=3) * scale)]
            for _ in range(8):
                pos = (rng.normal(size=3) * scale * 10 ** rng.uniform(-2, 1)).tolist()
                lines.append(update_cmd(pos, float(10 ** rng.uniform(-3.2, 6.2))))
        n_ok = 0
        for line in run_driver(exe, lines):
            t = line.split()
            assert int(t[1]) in codes, line
            if t[0] == "update" and int(t[1]) == 0:
                n_ok += 1
                vals = np.array(list(map(float, t[4:14])))
                assert np.all(np.isfinite(vals)), line
                assert int(t[3]) in (INTERSECT, RECOVERING, END, ENCLOSED)
        assert n_ok > 50


# =========================================================================== float vs double

@pytest.mark.parametrize("kind", KINDS)
def test_float_build_agrees_with_double(drivers, kind):
    rng = np.random.default_rng(3000 + KINDS.index(kind))
    compared = 0
    for _ in range(3):
        spec = random_spec(kind, rng)
        op = OPath(spec)
        L = float(rng.uniform(3, 8))
        seq = wiggle_positions(op, rng, 80, L)
        lines = [path_cmd(make_py(spec).c_fields()), init_cmd(seq[0])] + [update_cmd(p, L) for p in seq]
        r64 = [parse_update(line) for line in run_driver(drivers["f64"], lines)[1:]]
        r32 = [parse_update(line) for line in run_driver(drivers["f32"], lines)[1:]]
        for k, (a, b, pos) in enumerate(zip(r64, r32, seq)):
            scale = max(1.0, float(np.max(np.abs(pos))), L, a["progress"])
            assert b["rc"] == 0
            if a["mode"] != b["mode"]:
                # only at a mode boundary (cross-track ~ L)
                assert abs(a["cross"] - L) < 1e-4 * scale, (k, a, b)
                continue
            np.testing.assert_allclose(b["vtp"], a["vtp"], atol=1e-4 * scale, err_msg=f"step {k}")
            np.testing.assert_allclose(b["nearest"], a["nearest"], atol=1e-4 * scale)
            np.testing.assert_allclose(b["progress"], a["progress"], atol=1e-4 * scale)
            np.testing.assert_allclose(b["cross"], a["cross"], atol=1e-4 * scale)
            compared += 1
    assert compared > 200


# =========================================================================== sine arc length

def test_sine_arc_length_accuracy(drivers):
    """C progress (Gauss-Legendre) and paths.Sine (Fourier) against scipy quad."""
    for A, lam in [(0.5, 10.0), (3.0, 12.0), (10.0, 5.0), (15.9, 5.0)]:
        spec = dict(kind="sine", start=[0, 0, 0], direction=[1, 0, 0], amplitude=A, wavelength=lam,
                    length=300.0)
        op, py = OPath(spec), make_py(spec)
        us = np.random.default_rng(5).uniform(0, 300, 15)
        lines = [path_cmd(py.c_fields())] + [init_cmd(op.point(u)) for u in us]
        out = run_driver(drivers["f64"], lines)
        for u, line in zip(us, out):
            ref = op.arc(float(u))
            ci = parse_init(line)
            assert ci["s"] == pytest.approx(u, abs=1e-7)
            assert ci["progress"] == pytest.approx(ref, rel=1e-10)
            assert py.arc_length(u) == pytest.approx(ref, rel=1e-12)
        assert py.length == pytest.approx(op.arc(300.0), rel=1e-12)


# =========================================================================== paths.py

def test_paths_validation_names_argument():
    cases = [
        (lambda: qp.Line([0, 0], [1, 0, 0]), "start"),
        (lambda: qp.Line([0, 0, math.nan], [1, 0, 0]), "start"),
        (lambda: qp.Line([0, 0, 0], [0, 0, 0]), "direction"),
        (lambda: qp.Line([0, 0, 0], [1, 0, 0], 0.0), "length"),
        (lambda: qp.Line([0, 0, 0], [1, 0, 0], math.nan), "length"),
        (lambda: qp.Line([0, 0, 0], [1, 0, 0], "x"), "length"),
        (lambda: qp.Line([0, 0, 0], [1, 0, 0], -math.inf), "length"),
        (lambda: qp.Circle([0, 0, 0], 0.0), "radius"),
        (lambda: qp.Circle([0, 0, 0], math.inf), "radius"),
        (lambda: qp.Circle([0, 0, 0], 1.0, clockwise="yes"), "clockwise"),
        (lambda: qp.Circle([0, 0, 9e6], 1.0), "center"),
        (lambda: qp.Sine([0, 0, 0], [1, 0, 0.2], 1, 10, 50), "direction"),
        (lambda: qp.Sine([0, 0, 0], [1, 0, 0], math.inf, 10, 50), "amplitude"),
        (lambda: qp.Sine([0, 0, 0], [1, 0, 0], 1, 0, 50), "wavelength"),
        (lambda: qp.Sine([0, 0, 0], [1, 0, 0], 1, 10, math.inf), "length"),
        (lambda: qp.Sine([0, 0, 0], [1, 0, 0], 50, 10, 50), "slope"),
        (lambda: qp.Polyline([[0, 0, 0]]), "points"),
        (lambda: qp.Polyline([[0, 0], [1, 1]]), "points"),
        (lambda: qp.Polyline([[1, 1, 1], [1, 1, 1], [1, 1, 1]]), "distinct"),
        (lambda: qp.Polyline([[0, 0, 0], [1, math.inf, 0]]), "points[1]"),
        (lambda: qp.Polyline([[0, 0, 0], [1, 0, 0]], closed=2), "closed"),
        (lambda: qp.Parametric(5, 0, 1), "func"),
        (lambda: qp.Parametric(lambda t: (t, 0, 0), 1, 0), "t1"),
        (lambda: qp.Parametric(lambda t: (t, 0, 0), 0, math.nan), "t1"),
        (lambda: qp.Parametric(lambda t: (t, 0, 0), 0, 1, samples=1), "samples"),
        (lambda: qp.Parametric(lambda t: (t, 0), 0, 1), "func"),
        (lambda: qp.Parametric(lambda t: (t, math.nan, 0), 0, 1), "func"),
    ]
    for make, word in cases:
        with pytest.raises(ValueError, match=re.escape(word)):
            make()


def test_paths_c_fields_and_geometry():
    ln = qp.Line([1, 2, 3], [0, 3, 4], 10.0)
    f = ln.c_fields()
    assert f["kind"] == qp.KIND_LINE and f["direction"] == pytest.approx([0, 0.6, 0.8])
    assert isinstance(f["length"], float) and f["count"] == 0 and f["points"].shape == (0, 3)
    np.testing.assert_allclose(ln.point_at(5.0), [1, 5, 7])
    np.testing.assert_allclose(ln.point_at(50.0), [1, 8, 11])  # clamped at the end
    assert qp.Line([0, 0, 0], [1, 0, 0]).length == math.inf
    assert qp.Line([0, 0, 0], [1, 0, 0]).c_fields()["length"] == math.inf

    c = qp.Circle([1, 1, 5], 2.0, clockwise=True)
    f = c.c_fields()
    assert f["kind"] == qp.KIND_CIRCLE and f["clockwise"] == 1 and f["radius"] == 2.0
    assert c.closed and c.length == pytest.approx(4 * math.pi)
    np.testing.assert_allclose(c.point_at(0.0), [3, 1, 5], atol=1e-12)
    np.testing.assert_allclose(c.point_at(math.pi), [1, -1, 5], atol=1e-12)  # clockwise
    np.testing.assert_allclose(c.point_at(c.length + math.pi), [1, -1, 5], atol=1e-12)

    s = qp.Sine([0, 0, 0], [0, 2, 0], 1.5, 10.0, 35.0)
    f = s.c_fields()
    assert f["direction"] == [0.0, 1.0, 0.0] and f["length"] == 35.0 and f["amplitude"] == 1.5
    pts = s.point_at(np.linspace(0, s.length, 50))
    along = pts[:, 1]
    np.testing.assert_allclose(pts[:, 0], -1.5 * np.sin(2 * np.pi * along / 10.0), atol=1e-9)
    assert s.along_at(s.arc_length(12.3))[0] == pytest.approx(12.3, abs=1e-10)
    np.testing.assert_allclose(s.point_at(s.length), [0, 35, 0], atol=1e-9)

    p = qp.Polyline([[0, 0, 0], [3, 4, 0], [3, 4, 0], [3, 4, 12]], closed=False)
    f = p.c_fields()
    assert f["points"].dtype == np.float64 and f["points"].shape == (4, 3)
    assert f["points"].flags["C_CONTIGUOUS"] and f["count"] == 4 and f["closed"] == 0
    assert p.length == pytest.approx(17.0)
    np.testing.assert_allclose(p.point_at(5.0), [3, 4, 0])
    np.testing.assert_allclose(p.point_at(11.0), [3, 4, 6])
    pc = qp.Polyline([[0, 0, 0], [4, 0, 0], [4, 3, 0]], closed=True)
    assert pc.length == pytest.approx(12.0)
    np.testing.assert_allclose(pc.point_at(12.0 + 9.5), [2, 1.5, 0])
    for obj in (ln, c, s, p):
        f = obj.c_fields()
        assert type(f["kind"]) is int and type(f["count"]) is int and type(f["closed"]) is int
        assert all(type(x) is float for x in f["origin"] + f["direction"])


def test_parametric_closed_and_open():
    circ = qp.Parametric(lambda t: (5 * math.cos(t), 5 * math.sin(t), 2.0), 0.0, 2 * math.pi, samples=101)
    assert circ.closed and len(circ.points) == 100
    assert circ.length == pytest.approx(2 * math.pi * 5, rel=1e-3)
    helix = qp.Parametric(lambda t: (math.cos(t), math.sin(t), 0.5 * t), 0.0, 4 * math.pi, samples=200)
    assert not helix.closed and len(helix.points) == 200
    assert helix.c_fields()["kind"] == qp.KIND_POLYLINE


def test_parametric_runs_in_c(drivers):
    path = qp.Parametric(lambda t: (10 * math.cos(t), 6 * math.sin(t), 1.0), 0.0, 2 * math.pi,
                         samples=64)
    out = run_driver(drivers["f64"], [path_cmd(path.c_fields()), init_cmd([10.5, 0.2, 1.0]),
                                      update_cmd([10.5, 0.2, 1.0], 3.0)])
    c = parse_update(out[1])
    assert c["mode"] == INTERSECT and np.linalg.norm(c["vtp"] - [10.5, 0.2, 1.0]) == pytest.approx(3.0)
    assert c["vtp"][1] > 0.2  # counter-clockwise ahead


def _write(tmp_path, text, name="wp.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_load_waypoints_csv_ok(tmp_path):
    p = _write(tmp_path, "name,z,x,y\na,1,0,0\nb,1,10,0\n\nc,2,10,5\nd,2,10,5\ne,2,10,5\nf,3,0,5\n")
    with pytest.warns(UserWarning, match="dropped 2 duplicate"):
        poly = qp.load_waypoints_csv(p)
    np.testing.assert_allclose(poly.points, [[0, 0, 1], [10, 0, 1], [10, 5, 2], [0, 5, 3]])
    assert poly.dropped_duplicates == 2 and not poly.closed
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        q = qp.load_waypoints_csv(_write(tmp_path, " X , Y , Z \n0,0,0\n1,0,0\n1,1,0\n", "b.csv"),
                                  closed=True)
    assert q.closed and q.dropped_duplicates == 0 and q.length == pytest.approx(2 + math.sqrt(2))


@pytest.mark.parametrize("text,words", [
    ("", ["missing header"]),
    ("x,y\n0,0\n1,1\n", ["row 1", "z"]),
    ("x,y,z\n0,0,0\n1,abc,0\n", ["row 3", "'y'", "not a number", "abc"]),
    ("x,y,z\n0,0,0\n1,nan,0\n", ["row 3", "not finite"]),
    ("x,y,z\n0,0,0\n1,0,inf\n", ["row 3", "'z'", "not finite"]),
    ("x,y,z\n0,0,0\n1,0\n", ["row 3", "missing value", "'z'"]),
    ("x,y,z\n0,0,0\n1,,0\n", ["row 3", "missing value", "'y'"]),
    ("x,y,z\n0,0,0\n0,0,0\n0,0,0\n", ["fewer than 2 distinct"]),
    ("x,y,z\n5,5,5\n", ["fewer than 2 distinct"]),
    ("x,y,z\n0,0,0\n1e7,0,0\n", ["row 3", "exceeds"]),
])
def test_load_waypoints_csv_errors(tmp_path, text, words):
    p = _write(tmp_path, text)
    with pytest.raises(ValueError) as exc:
        qp.load_waypoints_csv(p)
    msg = str(exc.value)
    assert str(p) in msg
    for w in words:
        assert w in msg, msg


def test_load_waypoints_csv_missing_file(tmp_path):
    with pytest.raises(ValueError, match="cannot read"):
        qp.load_waypoints_csv(tmp_path / "nope.csv")


try:
    from hypothesis import given, settings, strategies as st

    _coord = st.floats(-1e3, 1e3, allow_nan=False)

    @settings(max_examples=60, deadline=None)
    @given(st.lists(st.tuples(_coord, _coord, _coord), min_size=2, max_size=12), st.booleans(),
           st.floats(0, 1))
    def test_polyline_point_at_on_path(pts, closed, frac):
        arr = np.array(pts)
        if np.all(arr == arr[0]):
            with pytest.raises(ValueError):
                qp.Polyline(arr, closed)
            return
        try:
            poly = qp.Polyline(arr, closed)
        except ValueError as exc:  # total length below MIN_SIZE
            assert "total length" in str(exc)
            return
        s = frac * poly.length
        x = poly.point_at(s)
        op = OPath(dict(kind="poly", points=pts, closed=closed))
        np.testing.assert_allclose(x, op.point(s), atol=1e-6 * max(1.0, np.abs(arr).max()))
except ImportError:  # pragma: no cover
    pass
