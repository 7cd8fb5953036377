"""The quadmpc version: generated drops carry it, the Python package reports it."""
__version__ = "0.2.0"
