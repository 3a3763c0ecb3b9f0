"""The scenario format (contract v1 and v2) as typed models: pure, validated on construction and assignment."""

from .load import error, parse_scenario, read_scenario
from .model import (
    PLANNER_FIELDS,
    Controller,
    Expect,
    FieldSpec,
    FleetVehicle,
    Flight,
    Noise,
    Scenario,
    Simulation,
    Vehicle,
    World,
)
from .schema import json_schema

__all__ = ["PLANNER_FIELDS", "Controller", "Expect", "FieldSpec", "FleetVehicle", "Flight", "Noise", "Scenario",
           "Simulation", "Vehicle", "World", "error", "json_schema", "parse_scenario", "read_scenario"]
