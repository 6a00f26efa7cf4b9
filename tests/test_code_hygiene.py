"""The code explains itself as it is: no comment or docstring carries a date (history goes in
commit messages, docs/ and the changelog)."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DATE = re.compile(r"\b(19|20)\d{2}-[01]\d-[0-3]\d\b")


def test_no_python_file_of_the_package_baselines_or_benchmarks_carries_a_date():
    found = [
        f"{path.relative_to(ROOT)}:{number}: {line.strip()}"
        for folder in ("robo_arena", "baselines", "benchmarks")
        for path in sorted((ROOT / folder).rglob("*.py"))
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1)
        if DATE.search(line)
    ]
    assert not found, "dates in code (history belongs in docs/changelog.md):\n" + "\n".join(found)
