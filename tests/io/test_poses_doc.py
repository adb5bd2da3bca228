"""docs/poses.md's examples are executable and pinned here."""

import doctest
from pathlib import Path


def test_poses_page_examples_run():
    page = Path(__file__).resolve().parents[2] / "docs" / "poses.md"
    flags = doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS
    result = doctest.testfile(str(page), module_relative=False, optionflags=flags)
    assert result.attempted > 15 and result.failed == 0
