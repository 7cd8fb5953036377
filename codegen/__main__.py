"""`python -m quadmpc_codegen [--out generated] [--check] [--new-maps]`: write (or verify) the
packaged drop.

The packaged drop is the one committed in generated/ (the report's cost and the smooth flight
cost, N = 5, dt = 0.08 s). Drops of other horizons, steps and weights: `quadmpc codegen`.

Writing reuses the model-derived files (CasADi maps, solver data, flight defaults) of the drop
already in --out when their maps hash (model.json) is the packaged spec's, so an edit of csrc/
needs no CasADi; --new-maps writes them anew. --check always renders new maps (CasADi), so the
drift check covers them.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .spec import PACKAGED


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m quadmpc_codegen", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("generated"))
    ap.add_argument("--check", action="store_true",
                    help="fail if --out differs from what the generator writes (CI drift check)")
    ap.add_argument("--new-maps", action="store_true",
                    help="write the CasADi maps anew even when their maps hash is unchanged")
    args = ap.parse_args(argv)
    from .emit import committed_maps, drift, render, write
    from .maps import NeedsCasadi

    try:
        if args.check:
            bad = drift(args.out, PACKAGED)
            if bad:
                print(f"{args.out}/ drifted from the generator: {bad}", file=sys.stderr)
                return 1
            print(f"{args.out}/ matches the generator")
            return 0
        found, why = (None, "--new-maps") if args.new_maps else committed_maps(args.out,
                                                                                 PACKAGED)
        files, meta = render(PACKAGED, found, why)
        write(args.out, files)
    except NeedsCasadi as exc:              # one line, exit 1 (as `quadmpc codegen`)
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except (OSError, ValueError) as exc:     # one line, no traceback
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else exc
        print(f"error: cannot write the drop to {args.out}: {reason}", file=sys.stderr)
        return 2
    how = "maps reused: their hash is unchanged" if found else "new maps written by CasADi"
    print(f"wrote the drop {PACKAGED.name!r} ({', '.join(meta['instances'])}) to "
          f"{args.out}/ ({how})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
