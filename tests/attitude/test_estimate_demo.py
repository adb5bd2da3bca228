"""The attitude demo on the real Tromso DEM, and the public surface of seacam.attitude."""

from __future__ import annotations

import seacam.attitude as attitude
from seacam.attitude.demo import demo_attitude

DEMO_ATOL_DEG = 0.02  # 2048 x 1536 px, haze, noise, blur, unmodelled k1 = -0.01


def test_public_surface_resolves():
    for name in attitude.__all__:
        assert getattr(attitude, name) is not None, name
    assert attitude.estimate_attitude.__module__ == "seacam.attitude.estimator.estimate"


def test_demo_attitude(real_data, tmp_path):
    result = demo_attitude(tmp_path, real_data("dem", "N69E018.hgt"))
    assert result["mode"] == "global" and result["yaw_observable"]
    for angle in ("roll", "pitch", "yaw"):
        assert abs(result["error_deg"][angle]) < DEMO_ATOL_DEG, angle
    for path in result["files"].values():
        assert (tmp_path / path.split("/")[-1]).stat().st_size > 10_000
