"""[expect] tables: what a scenario states about its own outcome, checked by --check and batch runs."""

from __future__ import annotations

from typing import Any


def check_expectations(expect: dict[str, Any], summary: dict[str, Any]) -> list[str]:
    """Return one message per [expect] entry that the summary does not meet (empty when all hold)."""
    failures: list[str] = []

    def value(key: str):
        return summary.get(key)

    for key, want in expect.items():
        if key == "status":
            got = value("status")
            if got not in want:
                failures.append(f"status: expected {' or '.join(want)}, got {got}")
            continue
        if key == "max_abs_control_max":
            controls = value("max_abs_control") or {}
            worst = max(controls.values()) if controls else None
            if worst is None or worst > want:
                failures.append(f"max_abs_control_max: expected <= {want:g}, got {worst}")
            continue
        base, _, bound = key.rpartition("_")
        got = value(base)
        if got is None and base.startswith("kinematic_deviation"):
            dev = (summary.get("field") or {}).get("kinematic_deviation") or {}
            got = dev.get(base.removeprefix("kinematic_deviation_"))
        if got is None:
            failures.append(f"{key}: the run reports no {base}")
        elif bound == "max" and not got <= want:
            failures.append(f"{key}: expected {base} <= {want:g}, got {got:g}")
        elif bound == "min" and not got >= want:
            failures.append(f"{key}: expected {base} >= {want:g}, got {got:g}")
    return failures
