"""The docs repeat the code only where the code makes them, and the README stays a front door."""

from __future__ import annotations

import re

import pytest

from crane_wind_sim.testing import SimOptions

from .docs_tables import ROOT, TABLES, current


@pytest.mark.parametrize('name', sorted(TABLES))
def test_generated_tables_match_the_code(name: str) -> None:
    """Each table of docs/ that repeats the code is what the code makes (python -m test.docs_tables)."""
    doc, make = TABLES[name]
    assert current(name) == make(), f'{doc}: table {name!r} is out of date: run python -m test.docs_tables'


def test_the_kit_table_names_every_option() -> None:
    """docs/testing-controllers.md lists every field of SimOptions, and no other."""
    text = (ROOT / 'docs' / 'testing-controllers.md').read_text(encoding='utf-8')
    row = next(line for line in text.splitlines() if line.startswith('| `@pytest.mark.crane_sim'))
    named = set(re.findall(r'`(\w+)`', row.split('|')[2]))
    assert named == set(SimOptions._fields)


def test_every_doc_is_linked_from_the_readme() -> None:
    """The README links each page of docs/, and every relative link of it resolves."""
    readme = (ROOT / 'README.md').read_text(encoding='utf-8')
    links = set(re.findall(r'\]\(([^)#]+)\)', readme))
    for page in (ROOT / 'docs').glob('*.md'):
        assert f'docs/{page.name}' in links, f'README.md does not link docs/{page.name}'
    for link in links:
        if '://' not in link:
            assert (ROOT / link).exists(), f'README.md links {link}, which does not exist'
