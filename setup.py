"""setuptools entry: here because cffi_modules cannot live in pyproject.toml, and because the
package list is computed: every package of the tree is found, so a subpackage added later
travels in the wheel without an edit (tests/test_wheel.py checks the built wheel)."""
from setuptools import find_packages, setup

# Top-level packages installed under their own names.
PACKAGES = find_packages(include=["quadmpc", "quadmpc.*", "quadmpc_tools", "quadmpc_tools.*",
                                  "firmware_sim", "firmware_sim.*"])
# codegen/ installs as quadmpc_codegen (package-dir in pyproject.toml), with its subpackages.
PACKAGES += ["quadmpc_codegen" + name[len("codegen"):]
             for name in find_packages(include=["codegen", "codegen.*"])]
# Data-only packages: the C library and the packaged drop (package-dir in pyproject.toml).
PACKAGES += ["quadmpc_codegen.csrc", "quadmpc.drop"]

setup(packages=sorted(set(PACKAGES)), cffi_modules=["quadmpc/_build_native.py:ffibuilder"])
