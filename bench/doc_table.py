"""Writing a bench script's table into docs/benchmarks.md, between the script's own pair of markers."""

from __future__ import annotations

from pathlib import Path

DOC = Path(__file__).resolve().parents[1] / "docs" / "benchmarks.md"


def write_between(marks: tuple[str, str], table: str, doc: Path = DOC) -> None:
    """Replace what stands between the two markers with `table` (the markers and the table appended when absent)."""
    text = doc.read_text()
    a, b = marks
    if a in text and b in text:
        text = text[: text.index(a) + len(a)] + "\n" + table + "\n" + text[text.index(b):]
    else:
        text += f"\n{a}\n{table}\n{b}\n"
    doc.write_text(text)
