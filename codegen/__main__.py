"""`python -m codegen [--out generated] [--check]`: regenerate (or verify) the C drop."""
from __future__ import annotations

import argparse
import filecmp
import sys
import tempfile
from pathlib import Path

from .emit import (F32_JERK_REGULARIZATION, MAX_ITER, SMOOTH_JERK_WEIGHT, copy_build_files,
                   generate)
from .model import Weights


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m codegen", description=__doc__)
    ap.add_argument("--out", type=Path, default=Path("generated"))
    ap.add_argument("--horizon", type=int, default=5, help="prediction steps N (report: 5)")
    ap.add_argument("--dt", type=float, default=0.08, help="step length in s (report: 0.08)")
    ap.add_argument("--max-iter", type=int, default=MAX_ITER,
                    help="active-set change cap per solve (docs/worst-case.md)")
    ap.add_argument("--w-position", type=float, default=1.0)
    ap.add_argument("--w-velocity", type=float, default=0.0)
    ap.add_argument("--w-acceleration", type=float, default=0.0)
    ap.add_argument("--w-jerk", type=float, default=0.0)
    ap.add_argument("--f32-jerk-regularization", type=float, default=F32_JERK_REGULARIZATION,
                    help="minimum jerk weight of the float32 instance (its numerics need it)")
    ap.add_argument("--smooth-jerk-weight", type=float, default=SMOOTH_JERK_WEIGHT,
                    help="jerk weight of the 'smooth' (flight) instances s32/s64")
    ap.add_argument("--check", action="store_true",
                    help="regenerate into a temp dir and fail if --out differs (CI drift check)")
    args = ap.parse_args(argv)
    weights = Weights(args.w_position, args.w_velocity, args.w_acceleration, args.w_jerk)
    opts = dict(horizon=args.horizon, dt=args.dt, max_iter=args.max_iter, weights=weights,
                f32_jerk_regularization=args.f32_jerk_regularization,
                smooth_jerk_weight=args.smooth_jerk_weight)
    if not args.check:
        files = generate(args.out, **opts)
        copy_build_files(args.out)
        print(f"wrote {len(files)} files to {args.out}/")
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        generate(Path(tmp), **opts)
        copy_build_files(Path(tmp))
        cmp = filecmp.dircmp(tmp, args.out)
        drift = cmp.diff_files + cmp.left_only + cmp.right_only
        drift = [f for f in drift if not f.startswith("__")]
        if drift:
            print(f"generated/ drifted from the generator: {sorted(drift)}", file=sys.stderr)
            return 1
    print(f"{args.out}/ matches the generator")
    return 0


if __name__ == "__main__":
    sys.exit(main())
