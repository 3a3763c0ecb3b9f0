"""Outputs: summaries and files (every file written atomically: a temporary name, then a rename)."""

from .files import (
    atomic_write_bytes,
    clean_json,
    write_animation,
    write_csv,
    write_figure,
    write_json,
    write_npz,
)
from .folder import cancel, check_target
from .summary import fleet_summary, plan_summary, run_summary
from .write import write_figures, write_plan, write_run

__all__ = ["atomic_write_bytes", "cancel", "check_target", "clean_json", "fleet_summary", "plan_summary", "run_summary",
           "write_animation", "write_csv", "write_figure", "write_figures", "write_json", "write_npz", "write_plan",
           "write_run"]
