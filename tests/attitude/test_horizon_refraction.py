"""``seacam attitude horizon`` against a sea horizon in closed form, precise enough that
refraction shows (issue 9, "tests that must be able to fail").

At 25 m the refracted dip (k = 0.13) is 0.0108 deg smaller than the geometric one; the
tolerance here is 0.004 deg, on a narrow camera (12000 px focal length, 0.0048 deg per
pixel). The truth: the dip arccos(R' / (R' + h)) with R' = R / (1 - k) (thesis eq. 4.3
on the effective earth), and the horizon's rows of a level pinhole camera pitched by theta
written out here: a line of sight at depression dip and relative azimuth alpha has camera
coordinates x = cos(dip) sin(alpha), y = sin(dip) cos(theta) + cos(dip) cos(alpha)
sin(theta), z = cos(dip) cos(alpha) cos(theta) - sin(dip) sin(theta) (y down, pitch up).
"""

from __future__ import annotations

import json
import math

import cv2
import numpy as np
from typer.testing import CliRunner

from seacam.cli import app
from seacam.geometry import Camera, camera_attitude, parse_camera

WIDTH, HEIGHT, FOCAL_PX = 1280, 960, 12000.0
ALTITUDE_M, LAT_DEG, PITCH_DEG, K = 25.0, 60.0, -0.4, 0.13
PITCH_ATOL_DEG = 0.004   # refraction moves the horizon by 0.0108 deg at 25 m
ROLL_ATOL_DEG = 0.01
TOML = f"""name = "narrow test camera"
width_px = {WIDTH}
height_px = {HEIGHT}
fx_px = {FOCAL_PX}
fy_px = {FOCAL_PX}
"""


def closed_form_rows(radius_m: float) -> np.ndarray:
    """Rows of the refracted sea horizon in every column (module docstring)."""
    r_eff = radius_m / (1.0 - K)
    dip = math.acos(r_eff / (r_eff + ALTITUDE_M))
    theta = math.radians(PITCH_DEG)
    alpha = np.linspace(-0.1, 0.1, 20001)
    x = math.cos(dip) * np.sin(alpha)
    y = math.sin(dip) * math.cos(theta) + math.cos(dip) * np.cos(alpha) * math.sin(theta)
    z = math.cos(dip) * np.cos(alpha) * math.cos(theta) - math.sin(dip) * math.sin(theta)
    u = (WIDTH - 1) / 2 + FOCAL_PX * x / z
    v = (HEIGHT - 1) / 2 + FOCAL_PX * y / z
    return np.interp(np.arange(WIDTH, dtype=float), u, v)


def sea_image(rows: np.ndarray, rng) -> np.ndarray:
    """A smooth sky brightening down to ``rows``, a brighter sea with waves below."""
    r = np.arange(HEIGHT)[:, None]
    sky_fraction = np.clip(rows[None, :] - (r - 0.5), 0.0, 1.0)
    sky = 0.35 + 0.2 * np.clip(r / rows[None, :], 0, 1) ** 2
    waves = cv2.resize(rng.normal(0, 1, (HEIGHT // 4 + 2, WIDTH // 32 + 2)).astype(np.float32),
                       (WIDTH, HEIGHT), interpolation=cv2.INTER_CUBIC)
    fade = np.clip((r - rows[None, :]) / 20.0, 0.0, 1.0)
    image = sky_fraction * sky + (1 - sky_fraction) * (0.62 + 0.04 * waves * fade)
    image = cv2.GaussianBlur(image.astype(np.float32), (0, 0), 0.8) + rng.normal(0, 0.01, image.shape)
    return np.clip(np.round(image * 255), 0, 255).astype(np.uint8)


def test_attitude_horizon_resolves_refraction(tmp_path, rng):
    spec = parse_camera(TOML)
    radius_m = Camera.from_pose(spec, LAT_DEG, 0.0, ALTITUDE_M, camera_attitude(0, 0, 0)).radius_m
    assert 6.35e6 < radius_m < 6.40e6  # an earth radius at 60 deg
    rows = closed_form_rows(radius_m)
    image = tmp_path / "sea.png"
    cv2.imwrite(str(image), sea_image(rows, rng))
    (tmp_path / "narrow.toml").write_text(TOML)
    result = CliRunner().invoke(app, ["attitude", "horizon", str(image), "--out", str(tmp_path / "h.csv"),
                                      "--camera", str(tmp_path / "narrow.toml"), "--altitude-m", str(ALTITUDE_M),
                                      "--lat-deg", str(LAT_DEG), "--method", "sea", "--json"],
                                catch_exceptions=False)
    assert result.exit_code == 0, result.output
    found = json.loads(result.output)["images"][0]
    assert abs(found["pitch_deg"] - PITCH_DEG) < PITCH_ATOL_DEG
    assert abs(found["roll_deg"]) < ROLL_ATOL_DEG
