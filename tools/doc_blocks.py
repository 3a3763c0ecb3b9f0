"""The marked blocks of a Markdown page that a tool writes from fresh runs (`<!-- name -->` ... `<!-- /name -->`):
read the committed one, write a new one atomically (a temporary name, then rename)."""

from __future__ import annotations

import re
from pathlib import Path


def committed(text: str, start: str, end: str) -> str:
    return text[text.index(start) + len(start): text.index(end)].strip()


def write(doc: Path, start: str, end: str, body: str) -> None:
    text = doc.read_text()
    new = re.sub(re.escape(start) + ".*?" + re.escape(end), lambda _: f"{start}\n{body}\n{end}", text, flags=re.S)
    tmp = doc.with_suffix(doc.suffix + ".tmp")
    tmp.write_text(new)
    tmp.replace(doc)
