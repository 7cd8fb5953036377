"""`python -m quadmpc_codegen [--out generated] [--check]`: write (or verify) the packaged drop.

The packaged drop is the one committed in generated/ (the report's cost and the smooth flight
cost, N = 5, dt = 0.08 s). Drops of other horizons, steps and weights: `quadmpc codegen`.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .spec import PACKAGED


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m quadmpc_codegen", description=__doc__)
    ap.add_argument("--out", type=Path, default=Path("generated"))
    ap.add_argument("--check", action="store_true",
                    help="fail if --out differs from what the generator writes (CI drift check)")
    args = ap.parse_args(argv)
    from .emit import drift, generate

    if args.check:
        bad = drift(args.out, PACKAGED)
        if bad:
            print(f"{args.out}/ drifted from the generator: {bad}", file=sys.stderr)
            return 1
        print(f"{args.out}/ matches the generator")
        return 0
    try:
        meta = generate(args.out, PACKAGED)
    except (OSError, ValueError) as exc:     # one line, no traceback
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else exc
        print(f"error: cannot write the drop to {args.out}: {reason}", file=sys.stderr)
        return 2
    print(f"wrote the drop {PACKAGED.name!r} ({', '.join(meta['instances'])}) to {args.out}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
