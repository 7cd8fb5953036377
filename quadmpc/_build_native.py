"""setuptools entry for the packaged extension quadmpc._native, built from generated/.

Every source of the drop goes into one extension, so the float32 and float64 instances of both
costs live side by side under their prefixes, exactly as they would in firmware."""
from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))   # _binding, without quadmpc/__init__
from _binding import make_builder  # noqa: E402

ffibuilder = make_builder(ROOT / "generated", "quadmpc._native", relative_to=ROOT)

if __name__ == "__main__":
    ffibuilder.compile(verbose=True)
