"""docs/conventions.md's examples are executable and pinned here."""

import doctest
from pathlib import Path


def test_conventions_page_examples_run():
    page = Path(__file__).resolve().parents[1] / "docs" / "conventions.md"
    result = doctest.testfile(str(page), module_relative=False, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 10 and result.failed == 0
