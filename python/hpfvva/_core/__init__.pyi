"""
hpfvva C++ core: the harmonic planners of section II and the virtual velocity attractor
"""
from __future__ import annotations
from . import geometry
from . import planner
from . import control
__all__: list[str] = ['SettingError', 'control', 'geometry', 'planner']
class SettingError(ValueError):
    pass
