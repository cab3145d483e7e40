"""The README's "Where things live" table says what test_layering.py enforces."""

import re
from pathlib import Path

from test_layering import ALLOWED_IMPORTS

README = Path(__file__).resolve().parents[1] / "README.md"


def readme_layering_table(text: str) -> dict[str, set[str]]:
    """Subpackage -> the subpackages its "may import" cell names ("all but x" is expanded)."""
    section = text.split("## Where things live", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("| `")]
    names = [re.match(r"\| `(\w+)`", row).group(1) for row in rows]
    table = {}
    for name, row in zip(names, rows):
        cell = row.rstrip().rstrip("|").rsplit("|", 1)[1].strip()
        mentioned = set(re.findall(r"`(\w+)`", cell))
        if cell.startswith("all but"):
            table[name] = set(names) - mentioned - {name}
        else:
            table[name] = mentioned
    return table


def test_readme_table_matches_allowed_imports():
    assert readme_layering_table(README.read_text()) == ALLOWED_IMPORTS


def test_the_table_parser_reads_all_but_and_dashes():
    text = ("## Where things live\n\n| subpackage | holds | may import |\n|---|---|---|\n"
            "| `core` | numpy, `types` | — |\n| `a` | x | `core` |\n| `b` | y | all but `a` |\n\n## Next\n"
            "| `z` | not | `core` |\n")
    assert readme_layering_table(text) == {"core": set(), "a": {"core"}, "b": {"core"}}
