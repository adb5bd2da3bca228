import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seacam.errors import BadInputError
from seacam.geometry import Distortion, Intrinsics, load_camera

ATOL_DEG = 1e-9
ATOL_PX = 1e-6


def test_tau2_19mm_field_of_view_is_32_by_26_deg():
    # thesis 5.3.3 / 6.2: "a 32 x 26 deg angle of view" (rounded to a degree there)
    hfov, vfov = load_camera("flir-tau2-19mm").intrinsics.fov_deg
    assert hfov == pytest.approx(2 * math.degrees(math.atan(640 * 17e-3 / 2 / 19)), abs=ATOL_DEG)
    assert round(hfov) == 32 and round(vfov) == 26


def test_dji_fc350_field_of_view_is_the_data_sheets():
    hfov, vfov = load_camera("dji-fc350").intrinsics.fov_deg
    assert hfov == pytest.approx(83.6, abs=1e-9) and vfov == pytest.approx(50.2, abs=1e-9)


def test_pixel_angle_is_eq_3_8():
    k = load_camera("lumix-gf6-45mm").intrinsics
    assert k.pixel_angle_rad() == pytest.approx(2 * math.atan(3.45e-3 / (2 * 45.0)), rel=1e-12)


def test_datasheet_values_and_centre():
    k = Intrinsics.from_datasheet(640, 512, 17.0, 19.0)
    assert k.fx == pytest.approx(19.0 / 17e-3) and k.cx == 319.5 and k.cy == 255.5


def test_scaled_keeps_angles():
    k = load_camera("lumix-gf6-45mm").intrinsics
    half = k.scaled(0.5)
    assert half.width == 2304 and half.fov_deg == pytest.approx(k.fov_deg, abs=1e-9)


def test_bad_intrinsics_name_the_field():
    with pytest.raises(BadInputError, match="fx_px"):
        Intrinsics(-1.0, 1.0, 0.0, 0.0, 10, 10)
    with pytest.raises(BadInputError, match="width_px"):
        Intrinsics(1.0, 1.0, 0.0, 0.0, 0, 10)
    with pytest.raises(BadInputError, match="k1"):
        Distortion(k1=float("nan"))


LENS = Intrinsics(1100.0, 1098.0, 702.0, 468.0, 1404, 936, skew=0.3)


@settings(max_examples=60, deadline=None)
@given(
    u=st.floats(0, 1403), v=st.floats(0, 935),
    k1=st.floats(-0.15, 0.3), k2=st.floats(-0.05, 0.2), p1=st.floats(-0.002, 0.002),
    p2=st.floats(-0.002, 0.002), k3=st.floats(0.0, 0.1),
)
def test_distortion_round_trips(u, v, k1, k2, p1, p2, k3):
    d = Distortion(k1, k2, p1, p2, k3)
    pixel = np.array([[u, v]])
    back = d.distort(d.undistort(pixel, LENS), LENS)
    assert np.allclose(back, pixel, atol=1e-4)


@settings(max_examples=60, deadline=None)
@given(u=st.floats(0, 1403), v=st.floats(0, 935), k1=st.floats(-0.6, -0.15))
def test_strong_barrel_distortion_round_trips_or_says_unreachable(u, v, k1):
    d = Distortion(k1)
    pixel = np.array([[u, v]])
    ideal = d.undistort(pixel, LENS)
    if np.isnan(ideal).any():
        # unreachable: the furthest pixel the lens model reaches is nearer the centre
        edge = d.distort([[d.max_radius * 0.999999, 0.0]], Intrinsics(1.0, 1.0, 0.0, 0.0, 1, 1))[0, 0]
        x, y = LENS.pixels_to_normalized(pixel)[0]
        assert np.hypot(x, y) > edge * 0.999
    else:
        # near the fold the iteration converges slowly; undistort guarantees 1e-3 px
        assert np.allclose(d.distort(ideal, LENS), pixel, atol=1e-3)


def test_rays_beyond_the_fold_of_the_lens_model_are_not_imaged():
    d = Distortion(k1=-0.3)  # r (1 - 0.3 r^2) folds back at r = 1.054
    assert d.max_radius == pytest.approx(1 / np.sqrt(0.9), abs=1e-3)
    assert np.isnan(d.distort([[1.5, 0.0]], LENS)).all()
    assert np.isfinite(d.distort([[0.9, 0.0]], LENS)).all()


def test_distortion_matches_the_brown_conrady_formula():
    k = Intrinsics(1000.0, 1000.0, 500.0, 400.0, 1000, 800)
    d = Distortion(-0.2, 0.05, 0.001, -0.002, 0.01)
    x, y = 0.3, -0.2
    r2 = x * x + y * y
    radial = 1 - 0.2 * r2 + 0.05 * r2**2 + 0.01 * r2**3
    xd = x * radial + 2 * 0.001 * x * y + (-0.002) * (r2 + 2 * x * x)
    yd = y * radial + 0.001 * (r2 + 2 * y * y) + 2 * (-0.002) * x * y
    assert np.allclose(d.distort([[x, y]], k), [[1000 * xd + 500, 1000 * yd + 400]], atol=1e-9)


def test_closed_form_distortion_equals_opencv_project_points(rng):
    import cv2

    k = Intrinsics(1100.0, 1098.0, 702.0, 468.0, 1404, 936)  # OpenCV ignores skew
    d = Distortion(-0.12, 0.03, 0.0007, -0.0004, 0.002)
    normalized = rng.uniform(-0.6, 0.6, (1000, 2))
    expected, _ = cv2.projectPoints(np.column_stack([normalized, np.ones(1000)]), np.zeros(3), np.zeros(3), k.matrix, d.coefficients)
    assert np.allclose(d.distort(normalized, k), expected.reshape(-1, 2), atol=1e-9)
