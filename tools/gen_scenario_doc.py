"""Rewrite docs/scenario.md's key tables from the scenario models' schema (hpfvva.scenario.reference).

    python tools/gen_scenario_doc.py          # write docs/scenario.md
    python tools/gen_scenario_doc.py --check  # exit 1 when the committed file differs
"""

from __future__ import annotations

import sys
from pathlib import Path

from hpfvva import translate
from hpfvva.scenario.reference import render
from hpfvva.scenario.schema import json_schema

DOC = Path(__file__).resolve().parent.parent / "docs" / "scenario.md"


def generated(text: str) -> str:
    return render(text, json_schema(translate.defaults()))


def main() -> int:
    text = DOC.read_text()
    new = generated(text)
    if "--check" in sys.argv[1:]:
        if new != text:
            print(f"{DOC}: key tables differ from the models; run python tools/gen_scenario_doc.py", file=sys.stderr)
            return 1
        return 0
    tmp = DOC.with_suffix(".md.tmp")
    tmp.write_text(new)
    tmp.replace(DOC)
    return 0


if __name__ == "__main__":
    sys.exit(main())
