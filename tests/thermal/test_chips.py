"""Chips cut at the frame's edges replicate the edge pixels as OpenCV's border does."""

import cv2
import numpy as np
import pytest

from seacam.thermal.chips import cut_chip


@pytest.mark.parametrize("centre", [(0, 0), (639, 511), (320, 256), (5, 500), (600, 3), (-3, -2)])
@pytest.mark.parametrize("side", [21, 64])
def test_a_chip_at_the_edge_replicates_the_edge(centre, side):
    image = np.random.default_rng(1).integers(0, 65535, (512, 640)).astype(np.uint16)
    pad = side + 4
    padded = cv2.copyMakeBorder(image, pad, pad, pad, pad, cv2.BORDER_REPLICATE)
    u0, v0 = centre[0] - side // 2 + pad, centre[1] - side // 2 + pad
    window = padded[v0:v0 + side, u0:u0 + side]
    expected = cv2.resize(window, (32, 32), interpolation=cv2.INTER_AREA if side >= 32 else cv2.INTER_LINEAR)
    assert np.array_equal(cut_chip(image, centre, side, 32), expected)
