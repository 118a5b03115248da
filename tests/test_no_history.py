"""The product speaks of the model, not of its history: no issue numbers, "the default
before ...", or dates in the package, the shipped configurations, the models, the scripts,
the tests, the README or the docs (CHANGELOG.md holds what changed and when)."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: What the product is made of (CHANGELOG.md is not: it is the history).
WHERE = ("taga_mj", "models", "scripts", "tests", "docs")
SUFFIXES = (".py", ".toml", ".md", ".xml", ".json", ".csv")
#: History, in the words it is written in.
HISTORY = {
    "an issue number": re.compile(r"\b[Ii]ssues? #?\d+"),
    "a former default": re.compile(r"\b(the )?default (before|since|then)\b|\bbefore issue\b"),
    "a date": re.compile(r"\b20\d\d-(0[1-9]|1[0-2])-(0[1-9]|[12]\d|3[01])\b"),
}


def _files():
    yield ROOT / "README.md"
    for top in WHERE:
        for p in sorted((ROOT / top).rglob("*")):
            if p.is_file() and p.suffix in SUFFIXES and p != Path(__file__):
                yield p


@pytest.mark.parametrize("what", sorted(HISTORY))
def test_no_history_in_the_product(what):
    pattern = HISTORY[what]
    found = []
    for p in _files():
        for n, line in enumerate(p.read_text(errors="replace").splitlines(), 1):
            if pattern.search(line):
                found.append(f"{p.relative_to(ROOT)}:{n}: {line.strip()[:100]}")
    assert not found, f"{what} in the product:\n" + "\n".join(found[:20])


def test_the_patterns_find_what_they_name():
    """Each pattern matches its own kind of history (so the test above can fail)."""
    assert HISTORY["an issue number"].search("as issue 17 asked")
    assert HISTORY["a former default"].search("q6-tuned, the default before")
    assert HISTORY["a date"].search('"made": "2026-12-20"')
    assert not HISTORY["a date"].search("seed 20261221")
