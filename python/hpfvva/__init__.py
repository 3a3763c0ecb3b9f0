"""hpfvva: harmonic potential field planning and virtual-velocity-attractor control of UAVs."""

from . import _core

__version__ = "0.1.0"
