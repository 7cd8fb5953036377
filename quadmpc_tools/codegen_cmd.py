"""`quadmpc codegen`: write a drop for your horizon, step and weights (float32 and float64 of
one cost), from an installed package: sources, public headers, qmpc.mk, CMakeLists.txt and
model.json (docs/codegen.md)."""
from __future__ import annotations

import os
import shutil
from pathlib import Path

import click

from . import validate as val
from .outputs import OutDir, RunOutput

#: which option a refused argument of quadmpc.codegen.spec_of comes from (the weights are
#: checked by their --w-* options before; what is left is their combination)
SPEC_OPTIONS = {"name": "--name", "horizon": "--horizon", "dt": "--dt", "max_iter": "--max-iter",
                "jerk_floor": "--jerk-floor"}
WEIGHT_OPTIONS = {"position": "--w-position", "velocity": "--w-velocity",
                  "acceleration": "--w-acceleration", "jerk": "--w-jerk"}


@click.command()
@click.option("--out", type=OutDir(), required=True,
              help="directory of the drop (created; its include/, src/, cmake/ are replaced)")
@click.option("--name", help="C prefix of every symbol, e.g. mympc -> mympc_f32_axis_solve")
@click.option("--horizon", type=int, help="prediction steps N (report: 5)")
@click.option("--dt", type=val.positive("s"), help="step and control period, s (report: 0.08)")
@click.option("--w-position", type=val.nonnegative(), default=1.0, show_default=True,
              help="weight of (target - p_i)^2")
@click.option("--w-velocity", type=val.nonnegative(), default=0.0, show_default=True,
              help="of v_i^2")
@click.option("--w-acceleration", type=val.nonnegative(), default=0.0, show_default=True,
              help="of a_i^2")
@click.option("--w-jerk", type=val.nonnegative(), default=0.0, show_default=True,
              help="of j_i^2 (the flight default uses 1e-4)")
@click.option("--jerk-floor", type=val.nonnegative(), default=None,
              help="smallest jerk weight any instance solves with  [default: 1e-9; 0 solves "
                   "the cost exactly, but w_j = 0 makes the flight loop unstable "
                   "(docs/flight.md)]")
@click.option("--max-iter", type=click.IntRange(min=1), default=None,
              help="active-set change cap per solve  [default: from the horizon, "
                   "docs/worst-case.md]")
@click.option("--bind/--no-bind", default=False, show_default=True,
              help="also build and load the drop's Python binding (needs a C compiler)")
@click.option("--packaged", is_flag=True,
              help="copy the packaged drop (the report and smooth costs, N = 5, dt = 0.08 s) "
                   "instead; needs no CasADi")
def codegen(out, name, horizon, dt, w_position, w_velocity, w_acceleration, w_jerk,
            jerk_floor, max_iter, bind, packaged):
    """Generate a solver drop. Use it from Python with quadmpc.load(OUT), from C with
    include OUT/qmpc.mk or add_subdirectory(OUT)."""
    from quadmpc import ArgumentError
    from quadmpc import codegen as cg

    if packaged:
        copy_packaged(out)
        return
    missing = [opt for opt, v in (("--name", name), ("--horizon", horizon), ("--dt", dt))
               if v is None]
    if missing:
        raise click.UsageError(f"missing {', '.join(missing)} (or --packaged)")

    weights = {"position": w_position, "velocity": w_velocity, "acceleration": w_acceleration,
               "jerk": w_jerk}
    from quadmpc_codegen.spec import check_weight

    for key, value in weights.items():    # each weight's range (both precisions), by option
        try:
            check_weight(key, value)
        except ValueError as exc:
            raise val.bad(WEIGHT_OPTIONS[key], exc) from None
    try:
        spec = cg.spec_of(name, horizon, dt, weights, max_iter, jerk_floor)
    except ArgumentError as exc:     # the option of the refused argument, when there is one
        option = SPEC_OPTIONS.get(exc.argument)
        raise (val.bad(option, exc) if option else click.UsageError(str(exc))) from None
    with RunOutput(out) as run:          # --out checked before generating; drop replaced whole
        try:
            meta = cg.generate(run.staging, name=name, horizon=horizon, dt=dt, weights=weights,
                               max_iter=spec.max_iter, jerk_floor=jerk_floor, bind=False)
        except RuntimeError as exc:          # no CasADi
            raise click.ClickException(str(exc)) from None
        except ValueError as exc:            # e.g. a cost the precision cannot resolve
            raise click.UsageError(str(exc)) from None
        if bind:                             # bound from the staged drop: a failure leaves
            import quadmpc                   # --out as it was (the binding is cached by
                                             # content hash, so the moved drop finds it)
            try:
                quadmpc.load(run.staging)
            except (ValueError, RuntimeError, OSError) as exc:
                text = " ".join(str(exc).split()).replace(str(run.staging), str(out))
                raise click.ClickException(f"--bind: {text} (nothing written)") from None
        replace_drop(run, out)
    click.echo(f"wrote drop {name!r} to {out}/ (N = {horizon}, dt = {dt:g} s, max_iter "
               f"{spec.max_iter}, content {meta['content_hash'][:12]})")
    for inst, m in meta["instances"].items():
        click.echo(f"  {inst}: {m['real']}, weights {m['weights']}, cond(R) "
                   f"{m['condition_d_map']:.3g}, stack estimate {m['stack_bytes_estimate']} B")
    click.echo(f"  C: #include \"{name}.h\"; make: include {out}/qmpc.mk; CMake: "
               f"add_subdirectory({out})")
    if bind:
        import quadmpc
        inst = quadmpc.load(out)
        click.echo(f"  Python: quadmpc.load({str(out)!r}) -> {inst}")
    else:
        click.echo(f"  Python: quadmpc.load({str(out)!r})")


def replace_drop(run: RunOutput, out: Path) -> None:
    """Move the staged drop into ``out``: its include/, src/ and cmake/ replace the old ones
    as whole directories (no file of an earlier drop is left among the new ones); other
    contents of ``out`` are kept."""
    staging = run.staging
    trash = Path(str(staging) + ".old")
    trash.mkdir()
    moved = []
    try:
        for sub in ("include", "src", "cmake"):
            if (out / sub).exists():
                os.rename(out / sub, trash / sub)
                moved.append(sub)
            if (staging / sub).exists():
                os.rename(staging / sub, out / sub)
        run.commit()                      # the top-level files (qmpc.mk, CMakeLists.txt, ...)
    except BaseException:
        for sub in moved:                 # put the old drop back
            if (out / sub).exists():
                shutil.rmtree(out / sub, ignore_errors=True)
            os.rename(trash / sub, out / sub)
        raise
    finally:
        shutil.rmtree(trash, ignore_errors=True)


def copy_packaged(out: Path) -> None:
    from quadmpc.instance import packaged_drop_dir

    src = packaged_drop_dir()
    if out.exists() and any(out.iterdir()):
        raise click.UsageError(f"--out {out} is not empty")
    with RunOutput(out) as run:
        shutil.copytree(src, run.staging, dirs_exist_ok=True,
                        ignore=shutil.ignore_patterns("__pycache__"))
        run.commit()
    click.echo(f"copied the packaged drop 'qmpc' to {out}/")
