"""Every "docs/paper.md, pitfall N" that the code, scenarios and docs cite names a pitfall docs/paper.md holds."""

from __future__ import annotations

import re

from conftest import ROOT

CITE = re.compile(r"docs/paper\.md, pitfalls? (\d+)(?:-(\d+))?")


def test_every_cited_pitfall_is_written_in_docs_paper():
    paper = (ROOT / "docs" / "paper.md").read_text()
    anchors = {int(n) for n in re.findall(r'<a id="pitfall-(\d+)"></a>', paper)}
    assert anchors == set(range(1, 11))
    cited = set()
    for folder in ("cpp", "python", "cli", "tests", "scenarios", "docs", "bench", "tools"):
        for path in (ROOT / folder).rglob("*"):
            if path.suffix not in (".py", ".cpp", ".hpp", ".toml", ".md", ".pyi") or not path.is_file():
                continue
            for a, b in CITE.findall(path.read_text(errors="replace")):
                cited |= set(range(int(a), int(b or a) + 1))
    cited |= {int(a) for a, _ in CITE.findall((ROOT / "README.md").read_text())}
    assert cited, "no citation found: the pattern is wrong"
    assert cited <= anchors, cited - anchors
    assert "NOTES.md item" not in paper
