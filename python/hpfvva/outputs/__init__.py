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
from .summary import fleet_summary, path_deviation, plan_summary, run_summary
from .write import write_figures, write_plan, write_run

__all__ = ["atomic_write_bytes", "clean_json", "fleet_summary", "path_deviation", "plan_summary", "run_summary",
           "write_animation", "write_csv", "write_figure", "write_figures", "write_json", "write_npz", "write_plan",
           "write_run"]
