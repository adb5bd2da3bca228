"""seacam.validate: the range checks every boundary uses (the CLI's ranges included)."""

import math

import pytest

from seacam.errors import BadInputError
from seacam.validate import in_range, interval_text


def test_closed_open_and_one_sided_ranges():
    assert in_range("x", 0.0, 0.0, 1.0) == 0.0
    with pytest.raises(BadInputError, match=r"x: must be in \(0, 1\], got 0"):
        in_range("x", 0, 0.0, 1.0, open_low=True)
    assert in_range("x", 1e300, 0.0, None) == 1e300
    with pytest.raises(BadInputError, match=r"must be in \[-inf, 5\]"):
        in_range("x", 6.0, None, 5.0)
    for bad in (math.nan, math.inf, -math.inf, "abc"):
        with pytest.raises(BadInputError):
            in_range("x", bad, None, None)


def test_integers_are_compared_exactly():
    top = 2**63 - 1  # float(top) rounds up past the bound
    assert in_range("--seed", top, 0, top) == top
    with pytest.raises(BadInputError, match="--seed"):
        in_range("--seed", top + 1, 0, top)
    assert interval_text(0, 2, open_low=True) == "(0, 2]"
