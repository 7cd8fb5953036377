"""Codegen as a tool, the way a user meets it: in a fresh venv outside the source tree,
`pip install 'quadmpc[codegen]'`, then `quadmpc codegen`, `quadmpc.load`, `AxisMPC(instance=)`,
`quadmpc sim --instance`, and C programs that build two drops into one binary through CMake
(add_subdirectory, and find_package after an install) and through their qmpc.mk fragments.

Slow (it installs the wheel and CasADi): QUADMPC_SKIP_INSTALL_TEST=1 skips it.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

pytestmark = pytest.mark.skipif(os.environ.get("QUADMPC_SKIP_INSTALL_TEST") == "1",
                                reason="QUADMPC_SKIP_INSTALL_TEST=1")


def run(cmd, cwd, env=None, timeout=900):
    proc = subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=timeout)
    assert proc.returncode == 0, (f"{' '.join(map(str, cmd))} failed ({proc.returncode})\n"
                                  f"{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return proc


#: built once per run: with pytest-xdist the tests using them share a worker (conftest.py)
BUILT_ONCE = ("user",)   # the user venv with CasADi


@pytest.fixture(scope="module")
def user(tmp_path_factory, wheel):
    """A fresh venv with quadmpc[codegen] installed from this checkout's wheel (conftest.py's,
    the one tests/test_wheel.py checks: what a user gets from the package index), and a work
    folder outside the source tree (nothing of the checkout on sys.path)."""
    base = tmp_path_factory.mktemp("user")
    venv = base / "venv"
    run([sys.executable, "-m", "venv", venv], base)
    env = dict(os.environ, QUADMPC_CACHE=str(base / "cache"), PYTHONPATH="")
    env.pop("VIRTUAL_ENV", None)
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env['PATH']}"
    run([venv / "bin" / "pip", "install", "-q", f"{wheel}[codegen]"], base, env, timeout=1800)
    work = base / "work"
    work.mkdir()
    return {"env": env, "work": work, "python": venv / "bin" / "python",
            "quadmpc": venv / "bin" / "quadmpc"}


@pytest.fixture(scope="module")
def drops(user):
    w, env, q = user["work"], user["env"], user["quadmpc"]
    run([q, "codegen", "--out", "alpha", "--name", "alpha", "--horizon", "8", "--dt", "0.05",
         "--w-jerk", "1e-4"], w, env)
    run([q, "codegen", "--out", "beta", "--name", "beta", "--horizon", "4", "--dt", "0.1",
         "--w-jerk", "1e-5", "--w-velocity", "0.01"], w, env)
    return w / "alpha", w / "beta"


def test_installed_package_is_not_the_checkout(user):
    out = run([user["python"], "-c", "import quadmpc, quadmpc_codegen; "
               "print(quadmpc.__file__); print(quadmpc_codegen.__file__)"], user["work"],
              user["env"]).stdout.split()
    assert all(str(ROOT) not in p for p in out), out


def test_generated_drop_loads_and_solves_from_python(user, drops):
    code = r"""
import json, quadmpc
inst = quadmpc.load("alpha")
mpc = quadmpc.AxisMPC("float32", instance=inst)
sol = mpc.solve(0, 0, 0, 1, quadmpc.AxisLimits(-10, 10, 3, -5, 5, 60))
ctrl = quadmpc.Controller(quadmpc.Vehicle(), None, instance=inst)
print(json.dumps({"name": inst.name, "horizon": inst.horizon, "dt": inst.dt,
                  "weights": dict(inst.weights), "mpc": [mpc.horizon, mpc.dt],
                  "status": sol.status.name, "n": len(sol.jerk), "ctrl_dt": ctrl.dt,
                  "version": quadmpc.__version__}))
"""
    out = json.loads(run([user["python"], "-c", code], user["work"], user["env"]).stdout)
    assert out["name"] == "alpha" and out["horizon"] == 8 and out["dt"] == 0.05
    assert out["weights"]["jerk"] == 1e-4 and out["mpc"] == [8, 0.05] and out["n"] == 8
    assert out["status"] == "SOLVED" and out["ctrl_dt"] == 0.05


def test_sim_flies_the_drop_at_its_own_period(user, drops):
    run([user["quadmpc"], "sim", "--instance", "alpha", "--duration", "6", "--no-noise",
         "--out", "sim_alpha"], user["work"], user["env"])
    s = json.loads((user["work"] / "sim_alpha" / "summary.json").read_text())
    assert s["control_period_s"] == 0.05 and s["instance"] == "alpha" and s["horizon"] == 8
    assert s["steps"] == 120 and s["solver_status_counts"]["INVALID_INPUT"] == 0


def test_codegen_without_casadi_says_how_to_get_it(user, tmp_path):
    env = dict(user["env"], PYTHONPATH=str(tmp_path))
    (tmp_path / "casadi.py").write_text("raise ImportError('no casadi here')\n")
    proc = subprocess.run([str(user["quadmpc"]), "codegen", "--out", "x", "--name", "x",
                           "--horizon", "5", "--dt", "0.1"], cwd=user["work"], env=env,
                          capture_output=True, text=True)
    assert proc.returncode == 1 and "pip install 'quadmpc[codegen]'" in proc.stderr


MAIN_C = r"""
#include <stdio.h>
#include "alpha.h"
#include "beta.h"
int main(void)
{
    const float s32[3] = {0.0f, 0.0f, 0.0f};
    const double s64[3] = {0.0, 0.0, 0.0};
    qmpc_dummy;
    alpha_f32_axis_limits_t la = {-10.0f, 10.0f, 3.0f, -5.0f, 5.0f, 60.0f};
    beta_f64_axis_limits_t lb = {-10.0, 10.0, 3.0, -5.0, 5.0, 60.0};
    alpha_f32_axis_result_t ra;
    beta_f64_axis_result_t rb;
    int sa = (int)alpha_f32_axis_solve(s32, 1.0f, &la, &ra);
    int sb = (int)beta_f64_axis_solve(s64, 1.0, &lb, &rb);
    printf("%d %d %d %d %s %s\n", sa, sb, ALPHA_F32_N, BETA_F64_N, ALPHA_VERSION_STRING,
           beta_status_name(sb));
    return sa != 0 || sb != 0;
}
""".replace("    qmpc_dummy;\n", "")


def check_output(exe: Path, cwd: Path):
    out = run([exe], cwd).stdout.split()
    assert out[:4] == ["0", "0", "8", "4"] and out[5] == "solved", out


@pytest.mark.skipif(shutil.which("cmake") is None, reason="cmake not installed")
def test_cmake_builds_two_drops_into_one_program(drops, tmp_path):
    alpha, beta = drops
    (tmp_path / "main.c").write_text(MAIN_C)
    (tmp_path / "CMakeLists.txt").write_text(f"""
cmake_minimum_required(VERSION 3.13)
project(two_drops C)
set(BETA_PRECISIONS "f64" CACHE STRING "" FORCE)
add_subdirectory("{alpha}" alpha)
add_subdirectory("{beta}" beta)
add_executable(two main.c)
target_compile_options(two PRIVATE -Wall -Wextra -Werror)
target_link_libraries(two PRIVATE quadmpc::alpha quadmpc::beta)
""")
    build = tmp_path / "build"
    run(["cmake", "-S", tmp_path, "-B", build], tmp_path)
    run(["cmake", "--build", build], tmp_path)
    check_output(build / "two", tmp_path)
    # the default build type is optimised (no build type would mean -O0)
    flags = (build / "alpha" / "CMakeFiles" / "alpha.dir" / "flags.make").read_text()
    assert "-O2" in flags and "-ffp-contract=off" in flags


@pytest.mark.skipif(shutil.which("cmake") is None, reason="cmake not installed")
def test_installed_drops_are_found_by_find_package(drops, tmp_path):
    prefix = tmp_path / "prefix"
    for drop in drops:
        build = tmp_path / f"build_{drop.name}"
        extra = ["-DBETA_PRECISIONS=f64"] if drop.name == "beta" else []
        run(["cmake", "-S", drop, "-B", build, f"-DCMAKE_INSTALL_PREFIX={prefix}", *extra],
            tmp_path)
        run(["cmake", "--build", build], tmp_path)
        run(["cmake", "--install", build], tmp_path)
    app = tmp_path / "app"
    app.mkdir()
    (app / "main.c").write_text(MAIN_C)
    (app / "CMakeLists.txt").write_text("""
cmake_minimum_required(VERSION 3.13)
project(app C)
find_package(quadmpc REQUIRED COMPONENTS alpha beta)
add_executable(app main.c)
target_link_libraries(app PRIVATE quadmpc::alpha quadmpc::beta)
""")
    build = app / "build"
    run(["cmake", "-S", app, "-B", build, f"-DCMAKE_PREFIX_PATH={prefix}"], app)
    run(["cmake", "--build", build], app)
    check_output(build / "app", app)


def test_make_fragments_of_two_drops_in_one_makefile(drops, tmp_path):
    alpha, beta = drops
    (tmp_path / "main.c").write_text(MAIN_C)
    (tmp_path / "Makefile").write_text(f"""
CFLAGS := -std=c99 -Wall -Wextra -Werror
ALPHA_BUILD_DIR := build/alpha
BETA_BUILD_DIR := build/beta
BETA_PRECISIONS := f64
include {alpha}/qmpc.mk
include {beta}/qmpc.mk
two: main.c $(ALPHA_LIB) $(BETA_LIB)
\t$(CC) $(CFLAGS) $(ALPHA_INCLUDES) $(BETA_INCLUDES) -o $@ main.c $(ALPHA_LIB) $(BETA_LIB) -lm
""")
    run(["make", "-s", "two"], tmp_path)
    check_output(tmp_path / "two", tmp_path)
