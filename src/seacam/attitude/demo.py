"""The attitude part of ``seacam demo``: a rendered photo of the real Norwegian coast, its
attitude found from the skyline alone, and its fig. 3.9 picture.

The scene: Balsfjorden south of Tromso (SRTM tile N69E018 in ../shared/data/dem, ~100 m
cells), a camera 100 m above the sea looking south-south-west at the mountains. The photo
is rendered with haze, noise, blur and a slight lens distortion; the estimate knows only
the position, the data-sheet camera (no distortion) and the DSM, and searches yaw over
0-360 deg.
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from seacam.io.data import data_dir

__all__ = ["demo_attitude", "demo_dem_path", "DEMO_POSITION", "DEMO_ATTITUDE_DEG"]

def demo_dem_path() -> Path:
    """The real DEM the demo flies over (SRTM tile N69E018, Tromso)."""
    return data_dir() / "dem" / "N69E018.hgt"


DEMO_POSITION = (69.5919, 18.8214, 100.0)      # lat_deg, lon_deg, alt_m
DEMO_ATTITUDE_DEG = (203.7, 1.1, -0.6)         # yaw, pitch, roll of the true camera
DEMO_CAMERA = "flir-cm3-kowa-8.5mm"            # 2048 x 1536 px, 45 x 35 deg


def demo_attitude(out_dir: Path, dem_path: Path | None = None, seed: int = 7) -> dict:
    """Render, detect, estimate; write ``attitude_skyline.png`` (detected and synthetic
    skylines on the photo) and ``attitude_photo.png`` to ``out_dir``.

    Returns a dict: true and estimated angles (degrees), their errors, residual, points,
    yaw uniqueness, seconds per step and the paths written.
    """
    import cv2

    from seacam.cli.attitude.estimate import write_skyline_plot
    from seacam.terrain import read_dsm
    from seacam.attitude.estimator.estimate import AttitudeEstimator, synthetic_skyline
    from seacam.attitude.skyline import SkylineDetectConfig, detect_skyline
    from seacam.terrain.skyline_elements import SkylineConfig, skyline_elements
    from seacam.geometry import Distortion, camera_attitude, load_camera
    from seacam.geometry.camera import Camera
    from seacam.sim.sensor import SensorModel
    from seacam.sim.skyline import SkylineRenderer, SkylineScene

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    dem_path = Path(dem_path) if dem_path is not None else demo_dem_path()
    lat, lon, alt = DEMO_POSITION
    yaw, pitch, roll = DEMO_ATTITUDE_DEG
    timings = {}

    start = time.perf_counter()
    dsm = read_dsm(dem_path)
    spec = load_camera(DEMO_CAMERA)
    truth = Camera.from_pose(spec, lat, lon, alt, camera_attitude(yaw, pitch, roll))
    sensor = SensorModel(noise_std=3.0, blur_sigma_px=1.0, distortion=Distortion(k1=-0.01))
    photo = SkylineRenderer(dsm, SkylineScene(haze_per_km=0.03)).render(truth, sensor, np.random.default_rng(seed))
    timings["render_s"] = time.perf_counter() - start

    start = time.perf_counter()
    detected = detect_skyline(photo.image, SkylineDetectConfig(method="threshold"), where="demo photo")
    timings["detect_s"] = time.perf_counter() - start

    start = time.perf_counter()
    elements = skyline_elements(dsm, lat, lon, alt, SkylineConfig(n_lines=2000))
    timings["skyline_elements_s"] = time.perf_counter() - start
    model = Camera.from_pose(replace(spec, distortion=Distortion()), lat, lon, alt, camera_attitude(0, 0, 0))
    estimate = AttitudeEstimator(elements, model).estimate(detected)
    timings["estimate_s"] = estimate.seconds

    photo_path = out_dir / "attitude_photo.png"
    cv2.imwrite(str(photo_path), photo.image)
    synthetic = synthetic_skyline(elements, model.with_attitude(estimate.ned_from_camera))
    yaw_text = f"{estimate.yaw_deg:.3f}" if estimate.yaw_observable else "unobservable"
    figure_path = write_skyline_plot(
        out_dir / "attitude_skyline.png", photo.image, detected, synthetic,
        f"Balsfjorden from {lat:.4f} N {lon:.4f} E, {alt:g} m: estimated roll {estimate.roll_deg:.3f}, "
        f"pitch {estimate.pitch_deg:.3f}, yaw {yaw_text} deg (true {roll}, {pitch}, {yaw})")
    yaw_error = ((estimate.yaw_deg - yaw + 180.0) % 360.0 - 180.0) if estimate.yaw_observable else None
    return {
        "true_deg": {"roll": roll, "pitch": pitch, "yaw": yaw},
        "estimated_deg": {"roll": estimate.roll_deg, "pitch": estimate.pitch_deg,
                          "yaw": estimate.yaw_deg if estimate.yaw_observable else None},
        "error_deg": {"roll": estimate.roll_deg - roll, "pitch": estimate.pitch_deg - pitch, "yaw": yaw_error},
        "yaw_observable": estimate.yaw_observable,
        "yaw_uniqueness": estimate.yaw_uniqueness,
        "residual_px": estimate.residual_px,
        "n_points": estimate.n_points,
        "mode": estimate.mode,
        "seconds": timings,
        "camera": DEMO_CAMERA,
        "dem": str(dem_path),
        "files": {"photo": str(photo_path), "skyline_figure": str(figure_path)},
    }
