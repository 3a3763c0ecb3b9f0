"""The JSON Schema of the scenario format (`hpfvva schema`), for editors with TOML schema support."""

from __future__ import annotations

from typing import Any

from .model import Scenario


def json_schema(defaults: dict[str, dict[str, Any]] | None = None) -> dict[str, Any]:
    """The schema; `defaults` (table -> key -> value) fills in the defaults the core holds."""
    schema = Scenario.model_json_schema(mode="validation")
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "hpfvva scenario"
    for table, values in (defaults or {}).items():
        props = schema.get("$defs", {}).get(table, {}).get("properties", {})
        for key, value in values.items():
            if key in props:
                props[key]["default"] = value
    return schema
