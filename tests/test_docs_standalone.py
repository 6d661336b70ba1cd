"""The repository stands alone: nothing in it cites the design notes kept outside it."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUTSIDE = re.compile(r"\b(DESIGN|STYLE)\.md\b|\bDESIGN \"|shared/seed|shared/DESIGN")


def test_code_docs_and_config_cite_nothing_outside_the_repository():
    files = [p for d in ("uavfire", "docs", "conf", "tests", "benchmarks") for p in (ROOT / d).rglob("*")
             if p.suffix in {".py", ".md", ".yaml"} and p.name != Path(__file__).name]
    files += [ROOT / "README.md", ROOT / "Makefile"]
    hits = [f"{p.relative_to(ROOT)}:{i}" for p in files for i, line in enumerate(p.read_text().splitlines(), 1)
            if OUTSIDE.search(line)]
    assert not hits, hits
