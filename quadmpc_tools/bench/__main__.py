"""`python -m quadmpc_tools.bench --out DIR [--quick] ...` (what `make bench` runs)."""
import sys

from .run import main

sys.exit(main())
