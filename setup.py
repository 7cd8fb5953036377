"""setuptools entry: only here because cffi_modules cannot live in pyproject.toml."""
from setuptools import setup

setup(cffi_modules=["quadmpc/_build_native.py:ffibuilder"])
