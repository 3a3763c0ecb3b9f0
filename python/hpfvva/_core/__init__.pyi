"""
hpfvva C++ core: the harmonic planners of section II and the virtual velocity attractor
"""
from __future__ import annotations

from . import control, geometry, planner

__all__: list[str] = ['SettingError', 'control', 'geometry', 'planner']
class SettingError(ValueError):
    pass
