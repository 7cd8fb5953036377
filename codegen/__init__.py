"""quadmpc code generator (build time): the CasADi model of the per-axis jerk MPC and the
C drops written from it. Importing this package needs no CasADi; writing new maps does
(codegen/maps.py: a drop whose maps hash is unchanged is regenerated without it)."""
from .spec import PACKAGED, DropSpec, InstanceSpec, Weights
from .version import __version__

__all__ = ["PACKAGED", "DropSpec", "InstanceSpec", "Weights", "__version__"]
