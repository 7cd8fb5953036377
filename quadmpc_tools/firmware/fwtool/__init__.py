"""The firmware checks: symbols, size, stack, SIL comparison, instruction counts."""
