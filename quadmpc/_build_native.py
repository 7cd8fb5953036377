"""setuptools entry for the packaged extension quadmpc._native, built from generated/.

Every source of the drop goes into one extension, so the float32 and float64 instances of both
costs live side by side under their prefixes, exactly as they would in firmware."""
from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# _binding.py loaded from its file, without quadmpc/__init__ (which needs the built extension)
_spec = importlib.util.spec_from_file_location("_quadmpc_binding",
                                               Path(__file__).resolve().parent / "_binding.py")
_binding = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_binding)

ffibuilder = _binding.make_builder(ROOT / "generated", "quadmpc._native", relative_to=ROOT)

if __name__ == "__main__":
    ffibuilder.compile(verbose=True)
