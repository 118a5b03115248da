"""docs/readings.md, the project's page of readings of the printed paper: every reading the
code cites by name is on it, every switched reading of the readings campaign is on it with
its configuration keys, and no citation points outside the repository."""

import re
from pathlib import Path

import pytest

from taga_mj.config.params import paper_config
from taga_mj.studies.readings import READINGS

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "readings.md"
#: Where the product cites readings: the package, the tests, the models, the scripts, the README.
CITING = [*(ROOT / "taga_mj").rglob("*.py"), *(ROOT / "taga_mj").rglob("*.toml"),
          *(ROOT / "tests").rglob("*.py"), *(ROOT / "models").iterdir(),
          *(ROOT / "scripts").rglob("*.py"), ROOT / "README.md"]
#: "reading NAME" and "readings NAME, NAME and NAME" as the code writes a citation.
_CITE = re.compile(r"\breadings? ((?:[a-z][a-z0-9]*_[A-Za-z0-9_]+|[a-z]+)"
                   r"(?:(?:, | and )(?:[a-z][a-z0-9]*_[A-Za-z0-9_]+|[a-z]+))*)")


def _page_names() -> set[str]:
    return set(re.findall(r"^### (\S+)$", PAGE.read_text(), flags=re.M))


def _cited() -> dict[str, set[str]]:
    names = _page_names()
    out: dict[str, set[str]] = {}
    for path in CITING:
        if path.is_file() and path.suffix in (".py", ".toml", ".md", ".xml"):
            for m in _CITE.finditer(path.read_text(errors="replace")):
                for name in re.split(r", | and ", m.group(1)):
                    # plain words after "reading" ("reading of", "reading is") are prose;
                    # a name with an underscore is always a citation
                    if "_" in name or name in names:
                        out.setdefault(name, set()).add(str(path.relative_to(ROOT)))
    return out


def test_every_cited_reading_is_on_the_page():
    names = _page_names()
    cited = _cited()
    missing = {n: sorted(p)[:3] for n, p in cited.items() if n not in names}
    assert not missing, f"cited but not on docs/readings.md: {missing}"
    # the citations are found at all (the pattern matches the code's form)
    assert {"adaptation", "foot_triangle", "foot_neutral", "ramp"} <= set(cited)


def test_every_switched_reading_is_on_the_page_with_its_keys():
    text = PAGE.read_text()
    names = _page_names()
    for r in READINGS:
        assert r.key in names, r.key
        section = text.split(f"### {r.key}\n", 1)[1].split("\n### ", 1)[0]
        for _, overrides in r.levels:
            for key in overrides:
                assert f"`{key}" in section, (r.key, key)


@pytest.mark.parametrize("key", sorted({k for r in READINGS for _, ov in r.levels for k in ov}))
def test_each_switch_on_the_page_is_a_configuration_key(key):
    group, name = key.split(".")
    assert hasattr(getattr(paper_config(), group), name), key


def test_no_citation_points_outside_the_repository():
    for path in CITING:
        if path.is_file() and path.suffix in (".py", ".toml", ".md", ".xml"):
            text = path.read_text(errors="replace")
            for outside in ("ERRATA", "shared/paper"):       # the file beside the clone
                assert outside not in text or path == Path(__file__), (path, outside)
